// xacktr experiment SPEC.json --out DIR [--parallel N]    train and evaluate every (setting, seed)
// xacktr experiment DIR --summarize                       redraw DIR's summary from its runs
// Resumable: finished runs are skipped, interrupted ones resumed from their checkpoint; SIGINT or
// SIGTERM stops every run with a checkpoint (exit 130). runtime/experiment.h has the spec.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <deque>
#include <map>
#include <thread>

#include "child_process.h"
#include "commands.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/runtime/experiment.h"

namespace xacktr::cli {
namespace {

struct ExperimentArgs {
  std::string spec_or_dir;
  std::string out;
  int parallel = 1;
  bool summarize = false;
  std::string evaluate_run;  // internal: the final evaluation of one run, in its own process
};

// One (setting, seed) on its way: training, then the final evaluation, each a child process.
struct Job {
  runtime::ExperimentRun run;
  bool evaluating = false;
};

std::string describe(const runtime::ExperimentRun& run) { return run.setting + " seed " + std::to_string(run.seed); }

// DIR/spec.json: the spec the runs belong to. A DIR made from another spec is refused.
void adopt_spec(const std::filesystem::path& spec_path, const std::filesystem::path& dir) {
  const std::string text = read_text_file(spec_path);
  const auto kept = dir / "spec.json";
  if (std::filesystem::exists(kept) && read_text_file(kept) != text) {
    throw_invalid_argument(dir.string() + " holds runs of another spec (" + kept.string() + " differs from " +
                           spec_path.string() + "): use a new --out");
  }
  std::filesystem::create_directories(dir);
  write_text_file_atomic(kept, text);
}

// Waits for a child that must succeed (the dataset solver); Error naming `what` otherwise.
void wait_for(pid_t pid, const std::string& what, const std::filesystem::path& log) {
  for (;;) {
    if (auto done = reap_child(); done && done->pid == pid) {
      if (done->code == 0) return;
      if (done->code == 130 || stop_requested()) throw CLI::RuntimeError(static_cast<int>(ExitCode::kInterrupted));
      throw_invalid_argument(what + " failed (exit " + std::to_string(done->code) + "), see " + log.string());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

std::filesystem::path ensure_dataset(const runtime::ExperimentSpec& spec, const std::filesystem::path& dir) {
  if (spec.dataset_env.empty()) return {};
  auto path = dir / "dataset.xexp";
  if (std::filesystem::exists(path)) return path;
  std::printf("dataset: %s, %d episodes (xacktr expert solve)\n", spec.dataset_env.c_str(), spec.dataset_episodes);
  std::fflush(stdout);
  const auto log = dir / "dataset.log";
  std::vector<std::string> args = {
      "expert", "solve", spec.dataset_env, "--episodes", std::to_string(spec.dataset_episodes), "--out", path.string()};
  if (const auto& m = spec.dataset_mask) {
    args.insert(args.end(), {"--mask", std::to_string(m->x) + "," + std::to_string(m->y) + "," +
                                           std::to_string(m->width) + "," + std::to_string(m->height)});
  }
  wait_for(spawn_self(args, log), "xacktr expert solve", log);
  return path;
}

pid_t start_job(const runtime::ExperimentSpec& spec, Job& job, const std::filesystem::path& dir,
                const std::filesystem::path& dataset) {
  const auto log = job.run.dir / "train.log";
  if (job.evaluating) return spawn_self({"experiment", dir.string(), "--evaluate-run", job.run.dir.string()}, log);
  const bool resume = runtime::run_state(job.run.dir) == runtime::RunState::kInterrupted;
  const auto config = runtime::write_run_config(spec, job.run, dataset);
  std::printf("%s: %s\n", describe(job.run).c_str(), resume ? "resuming" : "training");
  std::fflush(stdout);
  std::vector<std::string> args{"train", "--config", config.string(), "--no-dds"};
  if (resume) args.emplace_back("--resume");
  return spawn_self(args, log);
}

// Runs the jobs, `parallel` at a time. Returns the number of failed runs; throws the interrupted
// exit after every child has stopped.
int run_jobs(const runtime::ExperimentSpec& spec, std::deque<Job> queue, const std::filesystem::path& dir,
             const std::filesystem::path& dataset, int parallel) {
  std::map<pid_t, Job> running;
  int failed = 0;
  bool stopping = false;
  while (!running.empty() || (!stopping && !queue.empty())) {
    if (stop_requested() && !stopping) {
      stopping = true;
      std::vector<pid_t> pids;
      pids.reserve(running.size());
      for (const auto& [pid, job] : running) pids.push_back(pid);
      forward_stop(pids);
    }
    while (!stopping && !queue.empty() && static_cast<int>(running.size()) < parallel) {
      Job job = std::move(queue.front());
      queue.pop_front();
      const pid_t pid = start_job(spec, job, dir, dataset);
      running.emplace(pid, std::move(job));
    }
    const auto done = reap_child();
    if (!done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    const auto it = running.find(done->pid);
    if (it == running.end()) continue;
    Job job = std::move(it->second);
    running.erase(it);
    if (done->code == 0 && !job.evaluating) {
      job.evaluating = true;
      queue.push_front(std::move(job));
    } else if (done->code == 0) {
      std::printf("%s: finished\n", describe(job.run).c_str());
    } else if (done->code == 130 || stopping) {  // 130: stopped by SIGINT (exit code or signal)
      std::printf("%s: stopped (resumes on the next run of this command)\n", describe(job.run).c_str());
      stopping = true;
    } else {
      ++failed;
      std::printf("%s: failed with exit %d, see %s\n", describe(job.run).c_str(), done->code,
                  (job.run.dir / "train.log").c_str());
    }
    std::fflush(stdout);
  }
  if (stopping) throw CLI::RuntimeError(static_cast<int>(ExitCode::kInterrupted));
  return failed;
}

std::string command_line(const ExperimentArgs& a, const std::filesystem::path& dir) {
  return "xacktr experiment " + a.spec_or_dir + " --out " + dir.string() +
         (a.parallel > 1 ? " --parallel " + std::to_string(a.parallel) : std::string());
}

void run_experiment(const ExperimentArgs& a) {
  if (!a.evaluate_run.empty()) {
    const auto spec = runtime::load_experiment_spec(std::filesystem::path(a.spec_or_dir) / "spec.json");
    const auto e = runtime::evaluate_finished_run(spec, a.evaluate_run);
    std::printf("final evaluation: %d episodes, mean %.4f median %.4f\n", e.episodes, e.mean_return, e.median_return);
    return;
  }
  if (a.summarize) {
    const std::filesystem::path dir = a.spec_or_dir;
    const auto spec = runtime::load_experiment_spec(dir / "spec.json");
    runtime::summarize_experiment(spec, dir, "xacktr experiment " + dir.string() + " --summarize");
    std::printf("summary: %s, %s, %s\n", (dir / "summary.md").c_str(), (dir / "summary.csv").c_str(),
                (dir / "curves.png").c_str());
    return;
  }
  if (a.out.empty()) throw_invalid_argument("--out DIR is required to run an experiment");
  const std::filesystem::path dir = a.out;
  const auto spec = runtime::load_experiment_spec(a.spec_or_dir);
  adopt_spec(a.spec_or_dir, dir);
  catch_stop_signals();
  const auto dataset = ensure_dataset(spec, dir);
  std::deque<Job> queue;
  for (const auto& run : runtime::experiment_runs(spec, dir)) {
    if (runtime::run_state(run.dir) == runtime::RunState::kFinished) {
      std::printf("%s: finished before, skipped\n", describe(run).c_str());
    } else {
      queue.push_back({run});
    }
  }
  int failed = 0;
  try {
    failed = run_jobs(spec, std::move(queue), dir, dataset, a.parallel);
  } catch (const CLI::RuntimeError&) {
    runtime::summarize_experiment(spec, dir, command_line(a, dir));
    std::printf("interrupted: run the same command again to continue; summary so far: %s\n",
                (dir / "summary.md").c_str());
    throw;
  }
  runtime::summarize_experiment(spec, dir, command_line(a, dir));
  std::printf("summary: %s, %s, %s\n", (dir / "summary.md").c_str(), (dir / "summary.csv").c_str(),
              (dir / "curves.png").c_str());
  if (failed > 0) throw_invalid_argument(std::to_string(failed) + " run(s) failed; their train.log says why");
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto a = std::make_shared<ExperimentArgs>();
  auto* cmd = app.add_subcommand("experiment", "Train and evaluate a grid of settings x seeds, then summarize it");
  cmd->add_option("spec", a->spec_or_dir, "Experiment spec JSON (configs/experiments/), or DIR with --summarize")
      ->required();
  cmd->add_option("--out", a->out, "Experiment folder (one run folder per setting and seed)");
  cmd->add_option("--parallel", a->parallel, "Runs at a time")->check(CLI::Range(1, 64));
  cmd->add_flag("--summarize", a->summarize, "Only rewrite DIR's summary.md, summary.csv and curves.png");
  cmd->add_option("--evaluate-run", a->evaluate_run, "Internal: the final evaluation of one run folder of DIR")
      ->group("");
  cmd->callback([a] { run_experiment(*a); });
}

}  // namespace xacktr::cli
