// xacktr expert solve|record|replay|info: expert demonstrations (docs/expert.md).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <opencv2/highgui.hpp>
#include <opencv2/videoio.hpp>

#include "commands.h"
#include "env_cli.h"
#include "keyboard_actions.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/expert/cart_solver.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/go_explore.h"
#include "xacktr/expert/maze_solver.h"
#include "xacktr/expert/recorder.h"
#include "xacktr/expert/replay.h"
#include "xacktr/expert/solver.h"

namespace xacktr::cli {
namespace {

void make_parent_dir(const std::string& path) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

struct ExpertArgs {
  std::string env;
  std::string out;
  std::string file;
  std::string video;
  int episodes = 128;
  std::uint64_t seed = 1;
  bool per_trajectory = false;
  // Preprocessing of a solved dataset (the agent must train with the same for state resets).
  double sticky_action_prob = 0.0;
  int noop_max = 0;
  std::vector<int> mask;  // x, y, width, height: the region to mask instead of the env's HUD
  // Cartridge route search (docs/expert.md "Cartridge route solver").
  std::string cell;  // "room,x/8,y/8,inventory"; empty = the cartridge's defaults
  int iterations = 20000;
  std::size_t search_steps = 2'000'000;
  double target_score = 0.0;  // 0 = none
  int explore_steps = 50;
  int survive_steps = 4;
  int max_failures = 8;
};

void print_progress(const expert::SolveReport& r, int episodes) {
  std::printf("%ssolved %d/%d episodes, %zu steps, %d failed seeds%s", isatty(1) ? "\r" : "", r.episodes, episodes,
              r.steps, r.failures, isatty(1) ? "" : "\n");
  std::fflush(stdout);
}

void run_solve(const ExpertArgs& a) {
  emu::PreprocessConfig preprocess;
  preprocess.sticky_action_prob = a.sticky_action_prob;
  preprocess.noop_max = a.noop_max;
  if (!a.mask.empty())
    preprocess.mask = emu::Rect{.x = a.mask[0], .y = a.mask[1], .width = a.mask[2], .height = a.mask[3]};
  const auto meta = expert::make_meta(a.env, {}, preprocess);
  expert::SolveReport report;
  expert::ExpertDataset dataset;
  // The maze's shortest-path expert where it applies, else the snapshot route search.
  const auto spec_env = expert::make_dataset_env(meta, a.env);
  if (expert::MazeSolver::applies_to(*spec_env)) {
    expert::MazeSolver solver;
    dataset = expert::solve_dataset(meta, solver, {.episodes = a.episodes, .first_seed = a.seed}, &report, {},
                                    [&](const expert::SolveReport& r) { print_progress(r, a.episodes); });
  } else {
    expert::CartSolverOptions options = expert::default_cart_solver_options(spec_env->spec());
    if (!a.cell.empty()) options.cell = expert::parse_cell_dimensions(a.cell);
    if (options.cell.empty()) {
      throw_invalid_argument(a.env + ": no room/x/y/inventory/score info for the route search; give --cell");
    }
    options.max_iterations = a.iterations;
    options.max_search_steps = a.search_steps;
    if (a.target_score > 0.0) options.target_score = a.target_score;
    options.explore_steps = a.explore_steps;
    options.survive_steps = a.survive_steps;
    expert::CartSolver solver(meta, options);
    std::string cells;
    for (const auto& d : options.cell) {
      cells += (cells.empty() ? "" : ",") + d.info_name + (d.divisor > 1 ? "/" + std::to_string(d.divisor) : "");
    }
    std::printf("cart route search: cells %s, budget %d iterations / %zu steps%s\n", cells.c_str(),
                options.max_iterations, options.max_search_steps,
                a.target_score > 0.0 ? (", target score " + std::to_string(a.target_score)).c_str() : "");
    // Wall time is only reported, it never influences the search.
    auto started = std::chrono::steady_clock::now();
    std::clock_t started_cpu = std::clock();
    expert::SolveOptions solve = expert::route_solve_options();
    solve.episodes = a.episodes;
    solve.first_seed = a.seed;
    solve.max_failures = a.max_failures;
    dataset = expert::solve_dataset(meta, solver, solve, &report, {}, [&](const expert::SolveReport& r) {
      const auto now = std::chrono::steady_clock::now();
      const std::clock_t now_cpu = std::clock();
      const auto& s = solver.last_stats();
      std::printf(
          "%sepisode %d: score %.0f (first at search step %zu), %zu steps, %zu rooms on the route (%zu found), "
          "%zu cells, %d iterations, %zu search steps, %zu deaths, %.1f s (%.1f s CPU)%s\n",
          isatty(1) ? "\r" : "", r.episodes + r.failures, s.best_score, s.best_score_at_steps, s.plan_steps,
          s.plan_rooms, s.rooms, s.cells, s.iterations, s.steps, s.deaths,
          std::chrono::duration<double>(now - started).count(),
          static_cast<double>(now_cpu - started_cpu) / CLOCKS_PER_SEC, s.target_reached ? " (target)" : "");
      print_progress(r, a.episodes);
      started = now;
      started_cpu = now_cpu;
    });
  }
  make_parent_dir(a.out);
  expert::write_dataset(a.out, dataset);
  std::printf("\nwrote %s: %d trajectories, %zu steps\n", a.out.c_str(), report.episodes, report.steps);
}

void run_replay(const ExpertArgs& a) {
  const auto dataset = expert::read_dataset(a.file);
  cv::VideoWriter video;
  int frames = 0;
  expert::FrameCallback on_frame;
  if (!a.video.empty()) {
    on_frame = [&](std::size_t, std::size_t, const emu::Env& env) {
      const cv::Mat img = frame_to_bgr(emu::innermost(env).frame(), 2);
      if (!video.isOpened()) {
        video.open(a.video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, img.size());
        if (!video.isOpened()) throw_io(a.video, "cannot open video for writing");
      }
      video.write(img);
      ++frames;
    };
  }
  const auto report = expert::verify_dataset(dataset, a.file, on_frame);
  std::printf("%s: verified %zu trajectories, %zu steps (%zu frame hashes, %zu snapshots checked)\n", a.file.c_str(),
              report.trajectories, report.steps, report.frame_hashes_checked, report.snapshots_checked);
  if (!a.video.empty()) std::printf("video: %s (%d frames)\n", a.video.c_str(), frames);
}

void run_info(const ExpertArgs& a) {
  const auto dataset = expert::read_dataset(a.file);
  std::printf("%s\n", expert::format_stats(expert::dataset_stats(dataset), a.per_trajectory).c_str());
}

void run_record(const ExpertArgs& a) {
  const char* display = std::getenv("DISPLAY");
  if (display == nullptr || *display == '\0') {
    throw Error(ErrorKind::kInvalidArgument, "expert record needs a display (DISPLAY is not set)");
  }
  expert::Recorder recorder(expert::make_meta(a.env, {}, emu::PreprocessConfig{}));
  const std::string window = "xacktr expert record " + a.env;
  cv::namedWindow(window, cv::WINDOW_AUTOSIZE);
  std::printf(
      "arrows/WASD move, Q/E/Z/C diagonals, space fire; at episode end K keeps, D discards; Esc saves and quits\n");
  std::uint64_t seed = a.seed;
  recorder.begin_episode(seed);
  while (true) {
    cv::imshow(window, frame_to_bgr(recorder.core().frame(), 4));
    const int key = cv::waitKeyEx(recorder.episode_over() ? 0 : 1000 / 15);
    if (key == 27) break;
    if (recorder.episode_over()) {
      if (key == 'k' || key == 'K') {
        std::printf("kept episode %zu: %zu steps, return %.3f\n", recorder.keep(), recorder.episode_steps(),
                    recorder.episode_return());
      } else if (key == 'd' || key == 'D') {
        recorder.discard();
        std::printf("discarded\n");
      } else {
        continue;
      }
      recorder.begin_episode(++seed);
      continue;
    }
    (void)recorder.step(action_for_buttons(recorder.env().spec(), buttons_of_key(key)));
  }
  cv::destroyAllWindows();
  if (recorder.dataset().trajectories.empty()) {
    std::printf("no episode kept; nothing written\n");
    return;
  }
  make_parent_dir(a.out);
  expert::write_dataset(a.out, recorder.dataset());
  std::printf("wrote %s: %zu trajectories\n", a.out.c_str(), recorder.dataset().trajectories.size());
}

}  // namespace

void add_expert_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("expert", "Expert demonstrations: solve, record, replay, info");
  cmd->require_subcommand(1);
  auto a = std::make_shared<ExpertArgs>();

  auto* solve = cmd->add_subcommand("solve", "Produce demonstrations with an automatic expert");
  solve->add_option("env", a->env, "Environment, e.g. maze:my-way-home-very-sparse")->required();
  solve->add_option("--episodes", a->episodes, "Trajectories to produce")->check(CLI::Range(1, 100000));
  solve->add_option("--seed", a->seed, "First episode seed");
  solve->add_option("--out", a->out, "Dataset file to write")->required();
  solve->add_option("--sticky", a->sticky_action_prob, "Sticky-action probability of the dataset's preprocessing")
      ->check(CLI::Range(0.0, 0.99));
  solve->add_option("--noop-max", a->noop_max, "Random no-op start of the dataset's preprocessing (0 = none)")
      ->check(CLI::Range(0, 1000));
  solve
      ->add_option("--mask", a->mask,
                   "Region the dataset's preprocessing masks instead of the env's HUD: X,Y,WIDTH,HEIGHT in raw-frame "
                   "pixels (train with the same preprocess.mask)")
      ->delimiter(',')
      ->expected(4)
      ->check(CLI::Range(0, 4096));
  solve->add_option("--cell", a->cell,
                    "route search: cell dimensions, e.g. room,x/8,y/8,inventory (default: from the info)");
  solve->add_option("--iterations", a->iterations, "route search: explore phases per episode")
      ->check(CLI::Range(1, 100000000));
  solve->add_option("--search-steps", a->search_steps, "route search: agent steps searched per episode");
  solve->add_option("--target-score", a->target_score,
                    "route search: stop an episode's search at this score (0 = none)");
  solve->add_option("--explore-steps", a->explore_steps, "route search: agent steps per explore phase")
      ->check(CLI::Range(1, 100000));
  solve
      ->add_option("--survive-steps", a->survive_steps,
                   "route search: steps a state must survive before it is archived")
      ->check(CLI::Range(0, 10000));
  solve->add_option("--max-failures", a->max_failures, "route search: seeds without a plan before giving up");
  solve->callback([a] { run_solve(*a); });

  auto* record = cmd->add_subcommand("record", "Record your own play (needs a display)");
  record->add_option("env", a->env, "Environment")->required();
  record->add_option("--seed", a->seed, "First episode seed");
  record->add_option("--out", a->out, "Dataset file to write")->required();
  record->callback([a] { run_record(*a); });

  auto* replay = cmd->add_subcommand("replay", "Verify a dataset by deterministic replay, optionally render it");
  replay->add_option("file", a->file, "Dataset file")->required()->check(CLI::ExistingFile);
  replay->add_option("--video", a->video, "Write an AVI (MJPG) of every replayed frame");
  replay->callback([a] { run_replay(*a); });

  auto* info = cmd->add_subcommand("info", "Counts, returns and lengths of a dataset");
  info->add_option("file", a->file, "Dataset file")->required()->check(CLI::ExistingFile);
  info->add_flag("--per-trajectory", a->per_trajectory, "One line per trajectory");
  info->callback([a] { run_info(*a); });
}

}  // namespace xacktr::cli
