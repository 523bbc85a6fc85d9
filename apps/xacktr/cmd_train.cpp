// xacktr train --env ENV [--expert FILE] [--frames N] --out DIR [--config FILE] [--resume]
// Expert-augmented ACKTR; progress on stdout, logs and checkpoints in the run folder. SIGINT or
// SIGTERM stops cleanly with a final checkpoint and exit code 130 (resume with --resume); 0 only
// when the run reached its frames.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "commands.h"
#include "xacktr/core/error.h"
#include "xacktr/core/log.h"
#include "xacktr/emu/registry.h"
#include "xacktr/kfac/preconditioner.h"
#include "xacktr/metrics/exporter.h"
#include "xacktr/nn/build_info.h"
#include "xacktr/runtime/actor_pool.h"
#include "xacktr/runtime/communicator.h"
#include "xacktr/runtime/kernels.h"
#include "xacktr/runtime/plot.h"
#include "xacktr/runtime/trainer.h"

namespace xacktr::cli {
namespace {

struct TrainArgs {
  std::string config_file;
  bool resume = false;
  bool list_keys = false;
  // The schema's flags as given, in order: {"num_envs=8", "--envs 8"} (the setting, and the flag
  // for messages); applied before --set's.
  std::vector<std::pair<std::string, std::string>> flag_settings;
  std::vector<std::string> settings;  // --set KEY=VALUE, applied after the other flags
  std::string plot;
  int dds_domain = 0;
  double dds_wait_seconds = 0;
  bool no_dds = false;
};

runtime::Trainer* g_trainer = nullptr;

extern "C" void handle_stop_signal(int /*signal*/) {
  if (g_trainer != nullptr) g_trainer->stop();
}

// Trains with SIGINT/SIGTERM asking for a clean stop at the next update boundary.
runtime::TrainProgress run_with_stop_signals(runtime::Trainer& trainer) {
  g_trainer = &trainer;
  std::signal(SIGINT, handle_stop_signal);
  std::signal(SIGTERM, handle_stop_signal);
  const runtime::TrainProgress p = trainer.run();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_trainer = nullptr;
  return p;
}

// A rank other than 0: the same training, without output, metrics or files of its own.
void train_quietly(runtime::TrainConfig config, std::unique_ptr<runtime::Communicator> rank, bool resume) {
  config.progress_bar = false;
  runtime::TrainerHooks hooks;
  hooks.ranks = std::move(rank);
  runtime::Trainer trainer(std::move(config), std::move(hooks), resume);
  if (run_with_stop_signals(trainer).interrupted) throw CLI::RuntimeError(static_cast<int>(ExitCode::kInterrupted));
}

// The configuration before the flags: --config if given; when resuming without it, the run's own
// <out>/config.json (written when the run started), so that a resume continues with the run's
// settings even if this build's defaults differ; otherwise the defaults.
runtime::TrainConfig base_config(const TrainArgs& a) {
  if (!a.config_file.empty()) return runtime::load_train_config(a.config_file);
  if (!a.resume) return {};
  std::filesystem::path out = runtime::TrainConfig{}.out_dir;  // --out's, if given (the last one)
  for (const auto& [setting, flag] : a.flag_settings) {
    if (setting.starts_with("out=")) out = setting.substr(4);
  }
  const std::filesystem::path run_config = out / "config.json";
  if (!std::filesystem::exists(run_config)) return {};
  log_info("resuming with the run's configuration " + run_config.string() + " (flags override it)");
  return runtime::load_train_config(run_config);
}

// The rank of this process when mpirun started it (docs/scale-out.md), else none. Every rank
// runs the same command; rank 0 alone prints, publishes metrics and writes the run folder.
std::unique_ptr<runtime::Communicator> join_mpi_job() {
  if (!runtime::launched_by_mpirun()) return nullptr;
  auto world = runtime::make_mpi_communicator();
  if (world->size() == 1) return nullptr;
  return world;
}

void train_ranks(const TrainArgs& a, std::unique_ptr<runtime::Communicator> world);

void run_train(const TrainArgs& a) {
  auto world = join_mpi_job();
  if (!world) return train_ranks(a, nullptr);
  const int ranks = world->size();
  try {
    train_ranks(a, std::move(world));
  } catch (const CLI::RuntimeError&) {
    throw;  // every rank stopped at the same update (interrupted): a clean exit on each
  } catch (const std::exception& e) {
    // The peers may be waiting in a collective for this rank: end the whole job.
    const auto* error = dynamic_cast<const Error*>(&e);
    const int code = static_cast<int>(error != nullptr ? error->exit_code() : ExitCode::kFailure);
    log_error(std::string("this rank of ") + std::to_string(ranks) + " failed, ending the MPI job: " + e.what());
    runtime::mpi_abort(code);
    throw;
  }
}

// The run's configuration: the base (config_file, the run's own config.json or the defaults),
// then the flags.
runtime::TrainConfig configured(const TrainArgs& a) {
  runtime::TrainConfig config = base_config(a);
  for (const auto& [setting, flag] : a.flag_settings) {
    config = runtime::set_train_config_key(std::move(config), setting, flag);
  }
  for (const std::string& s : a.settings) config = runtime::set_train_config_key(std::move(config), s);
  config.validate();
  return config;
}

// Every rank trains rank 0's configuration (only rank 0's host needs the config files and the
// run folder): rank 0 builds it and broadcasts it as config.json text.
runtime::TrainConfig rank0_config(const TrainArgs& a, runtime::Communicator& world) {
  std::string text = world.rank() == 0 ? runtime::train_config_json(configured(a)) : std::string();
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  world.broadcast(bytes, 0);
  text.assign(bytes.begin(), bytes.end());
  runtime::TrainConfig config = runtime::parse_train_config(text, "rank 0's configuration");
  config.validate();
  return config;
}

void train_ranks(const TrainArgs& a, std::unique_ptr<runtime::Communicator> world) {
  const int rank = world ? world->rank() : 0;
  const int ranks = world ? world->size() : 1;
  runtime::TrainConfig config = world ? rank0_config(a, *world) : configured(a);
  if (rank != 0) return train_quietly(std::move(config), std::move(world), a.resume);

  std::printf("xacktr train: %s, %d envs x %d steps, %s frames, expert %s (%s), optimizer %s, out %s\n",
              config.env.c_str(), config.num_envs, config.rollout_steps, std::to_string(config.total_frames).c_str(),
              config.expert_path.empty() ? "none" : config.expert_path.c_str(),
              std::string(nn::to_string(config.expert_advantage)).c_str(), runtime::to_string(config.optimizer),
              config.out_dir.string().c_str());
  if (ranks > 1) {
    std::printf("data-parallel: %d ranks (%s), %d envs and %d expert samples each\n", ranks, world->transport(),
                config.num_envs / ranks, config.expert_batch / ranks);
  }
  const runtime::TrainConfig used = runtime::resolve_threads(config);
  const bool automatic = config.nn_threads == runtime::kAutoThreads || config.actor_threads == runtime::kAutoThreads;
  std::printf(
      "threads: nn %d, actors %d%s\n", used.nn_threads, used.actor_threads,
      automatic ? (" (\"auto\" on " + std::to_string(std::thread::hardware_concurrency()) + " cores)").c_str() : "");
  std::printf("%s\n", runtime::kernels_description().c_str());
  std::printf("K-FAC eigendecompositions: %s\n", kfac::eigendecomposition_backend().c_str());
  std::fflush(stdout);
  if (nn::faster_kernels_unused()) {
    log_info(
        "the nn kernels in use lack AVX2 + FMA and this CPU has both: training is about 2x slower than "
        "it could be. A portable build loads them from the glibc-hwcaps/ folders beside libxacktr_nn.so "
        "(docs/CONTRIBUTING.md, \"ISA variants\"): are they missing?");
  }
  // Metrics leave the process over DDS (docs/metrics.md); publishing never blocks training.
  std::unique_ptr<metrics::Exporter> exporter;
  runtime::TrainerHooks hooks;
  if (!a.no_dds) {
    std::string run_id = config.out_dir.filename().string();
    if (run_id.empty() || run_id.size() > metrics::kMaxRunIdBytes) run_id = "xacktr";
    exporter = std::make_unique<metrics::Exporter>(
        metrics::ExporterOptions{.run_id = run_id, .domain_id = static_cast<std::uint32_t>(a.dds_domain)});
    metrics::Exporter* ex = exporter.get();
    if (a.dds_wait_seconds > 0 && ex->available()) {
      const auto timeout = std::chrono::milliseconds(static_cast<long>(a.dds_wait_seconds * 1000));
      std::printf("waiting up to %.1f s for a metrics subscriber...\n", a.dds_wait_seconds);
      std::fflush(stdout);
      if (!ex->wait_for_readers(timeout)) log_warn("metrics: no subscriber matched; training without waiting longer");
    }
    hooks.on_progress = [ex](const runtime::ProgressRow& r) {
      (void)ex->publish(metrics::ProgressSample{.update = static_cast<std::uint64_t>(r.update),
                                                .frames = static_cast<std::uint64_t>(r.frames),
                                                .frames_per_second = r.frames_per_second,
                                                .episodes = static_cast<std::uint64_t>(r.episodes),
                                                .mean_return = r.mean_return,
                                                .median_return = r.median_return,
                                                .policy_loss = r.policy_loss,
                                                .value_loss = r.value_loss,
                                                .entropy = r.entropy,
                                                .expert_loss = r.expert_loss,
                                                .step_scale = r.step_scale,
                                                .learning_rate = r.learning_rate,
                                                .elapsed_seconds = r.seconds});
    };
    hooks.on_health = [ex](const runtime::HealthReport& h) {
      metrics::HealthSample sample;
      sample.update = static_cast<std::uint64_t>(h.update);
      for (const auto& r : h.rings) sample.rings.push_back({r.name, r.depth, r.capacity});
      for (const auto& t : h.threads) sample.threads.push_back({t.name, static_cast<float>(t.busy_fraction)});
      sample.parameter_version = h.parameter_version;
      sample.max_parameter_lag = h.max_parameter_lag;
      sample.mean_parameter_lag = h.mean_parameter_lag;
      sample.ranks = h.ranks;
      (void)ex->publish(std::move(sample));
    };
    hooks.on_episode = [ex,
                        milestones = emu::make_env(config.env)->spec().milestones](const runtime::EpisodeRecord& e) {
      (void)ex->publish(metrics::EpisodeEndSample{.env_id = static_cast<std::uint32_t>(e.env_index),
                                                  .frames = static_cast<std::uint64_t>(e.frames),
                                                  .episode_return = e.episode_return,
                                                  .length_steps = static_cast<std::uint32_t>(e.length_steps),
                                                  .cells_visited = static_cast<std::uint32_t>(e.cells_visited),
                                                  .milestones = emu::milestone_list(milestones, e.milestones)});
    };
  }
  hooks.ranks = std::move(world);
  runtime::Trainer trainer(config, std::move(hooks), a.resume);
  const runtime::TrainProgress p = run_with_stop_signals(trainer);
  const auto t = trainer.time_breakdown();
  std::printf("%s: %lld updates, %lld frames, %lld episodes, return mean %.3f median %.3f, %.0f frames/s\n",
              p.interrupted ? "stopped" : "done", static_cast<long long>(p.update), static_cast<long long>(p.frames),
              static_cast<long long>(p.episodes), p.mean_return, p.median_return, p.frames_per_second);
  const double other = t.wall - t.acting - t.inference - t.waiting - t.checkpointing - t.evaluating;
  std::printf("time: wall %.1f s\n", t.wall);
  std::string per_thread;
  for (std::size_t i = 0; i < t.actor_busy.size(); ++i) {
    char part[48];
    std::snprintf(part, sizeof part, "%s%.1f", i == 0 ? "" : " ", t.actor_busy[i]);
    per_thread += part;
  }
  // busy shares: the inference thread's own first when it steps a share (TimeBreakdown::actor_busy)
  const bool own_share = t.actor_busy.size() > static_cast<std::size_t>(used.actor_threads);
  const char* shares = !own_share               ? "actor threads"
                       : used.actor_threads > 0 ? "inference thread, actor threads"
                                                : "on the inference thread";
  const char* steps = used.actor_threads == 0 ? "stepping them itself"
                      : own_share             ? "stepping its share, then waiting for the actor threads"
                                              : "waiting for the actor threads";
  std::printf("  emulation + preprocessing: %.1f s (%s: %s s)\n", t.emulation, shares, per_thread.c_str());
  std::printf(
      "  inference thread: inference %.1f s, env steps %.1f s (%s), waiting for the learner %.1f s, checkpoints "
      "%.1f s, evaluations %.1f s, other %.1f s\n",
      t.inference, t.acting, steps, t.waiting, t.checkpointing, t.evaluating, other);
  std::printf("  learner thread: busy %.1f s, idle %.1f s\n", t.learner, t.learner_idle);
  std::printf("checkpoint: %s\n", trainer.checkpoint_path().string().c_str());
  if (!a.plot.empty()) {
    runtime::plot_run(config.out_dir, a.plot);
    std::printf("plot: %s\n", a.plot.c_str());
  }
  if (p.interrupted) {
    std::printf("interrupted before %s frames: continue with xacktr train --out %s --resume\n",
                std::to_string(config.total_frames).c_str(), config.out_dir.string().c_str());
    std::fflush(stdout);
    throw CLI::RuntimeError(static_cast<int>(ExitCode::kInterrupted));  // main() exits with it
  }
}

// The schema's flags (`--envs 8` for num_envs, `--clip-rewards` for a boolean), each recorded
// as a KEY=VALUE setting; values are checked with the config, as --set's are.
void add_config_key_flags(CLI::App& cmd, const std::shared_ptr<TrainArgs>& a) {
  for (const runtime::TrainConfigKeyInfo& k : runtime::train_config_schema()) {
    if (k.flag.empty()) continue;
    std::string help = k.doc;
    if (!k.range.empty()) help += " (" + k.range + ")";
    help += "; key " + k.path;
    const std::string flag = "--" + k.flag;
    if (k.is_switch) {
      cmd.add_flag_callback(
          flag, [a, path = k.path, flag] { a->flag_settings.emplace_back(path + "=true", flag); }, help);
    } else {
      const bool is_text = k.default_value.starts_with('"');
      cmd.add_option_function<std::string>(
             flag,
             [a, key = k.path + "=", flag = flag + " "](const std::string& v) {
               a->flag_settings.emplace_back(key + v, flag + v);
             },
             help)
          ->type_name(is_text ? "TEXT" : "NUMBER");
    }
  }
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  auto* cmd = app.add_subcommand("train", "Train an agent with expert-augmented ACKTR");
  cmd->add_option("--config", a->config_file, "JSON config file (docs/training.md); flags override it")
      ->check(CLI::ExistingFile);
  add_config_key_flags(*cmd, a);
  cmd->add_option("--set", a->settings,
                  "Any config key as KEY=VALUE, repeatable, after the other flags: --set kfac.kl_clip=0.01 "
                  "(keys: docs/training.md)");
  cmd->add_option("--plot", a->plot, "Write the training curve PNG here at the end");
  cmd->add_option("--dds-domain", a->dds_domain, "DDS domain for the metrics topics (xacktr metrics watch)")
      ->check(CLI::Range(0, 230));
  cmd->add_option("--dds-wait", a->dds_wait_seconds,
                  "Wait up to this many seconds for a metrics subscriber before training (best-effort samples "
                  "written before it is matched are lost)")
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_flag("--no-dds", a->no_dds, "Do not publish metrics over DDS");
  cmd->add_flag("--resume", a->resume,
                "Continue from <out>/checkpoint.xckpt, with <out>/config.json's settings unless --config is given");
  cmd->add_flag("--list-keys", a->list_keys, "Print every config key (default, allowed values, meaning) and exit");
  cmd->callback([a] {
    if (a->list_keys) {
      std::fputs(runtime::train_config_table().c_str(), stdout);
      return;
    }
    run_train(*a);
  });
}

}  // namespace xacktr::cli
