// xacktr eval RUN_DIR|MODEL_DIR [--episodes N] [--greedy] [--video out.avi] [--visits visits.png]
// xacktr export RUN_DIR --out MODEL_DIR
// xacktr plot RUN_DIR --out curve.png
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <set>

#include "commands.h"
#include "env_cli.h"
#include "xacktr/core/error.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/runtime/evaluate.h"
#include "xacktr/runtime/plot.h"
#include "xacktr/runtime/trainer.h"
#include "xacktr/runtime/visit_map.h"

namespace xacktr::cli {
namespace {

struct EvalArgs {
  std::string run_dir;
  int episodes = 5;
  std::uint64_t seed = 12345;
  bool greedy = false;
  std::string video;
  std::string visits;
};

void run_eval(const EvalArgs& a) {
  const runtime::RunModel model = runtime::load_run_model(a.run_dir);
  nn::Network net(model.architecture);
  net.set_params(model.params);
  cv::VideoWriter video;
  int video_frames = 0;
  std::map<std::int64_t, int> visits;
  std::vector<std::set<std::int64_t>> seen(static_cast<std::size_t>(a.episodes));
  runtime::EvalOptions options{.episodes = a.episodes, .seed = a.seed, .greedy = a.greedy};
  if (!a.video.empty()) {
    options.on_step_env0 = [&](const emu::Env& env) {
      const cv::Mat img = frame_to_bgr(emu::innermost(env).frame(), 3);
      if (!video.isOpened()) {
        video.open(a.video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 15.0, img.size());
        if (!video.isOpened()) throw_io(a.video, "cannot open video for writing");
      }
      video.write(img);
      ++video_frames;
    };
  }
  if (!a.visits.empty()) {
    // Every room an episode was in, its start room included (on_step also runs after reset).
    options.on_step = [&](int episode, const emu::Env& env) {
      const int room = emu::info_index(env.spec(), "room");
      if (room >= 0) seen[static_cast<std::size_t>(episode)].insert(env.info()[static_cast<std::size_t>(room)]);
    };
  }
  const auto make = [&](int) {
    return emu::make_preprocessed(emu::make_env(model.config.env), model.config.preprocess);
  };
  const runtime::EvalResult r = runtime::evaluate_policy(net, make, options);
  for (std::size_t i = 0; i < r.returns.size(); ++i) {
    std::printf("episode %zu: return %.4f, %d steps\n", i, r.returns[i], r.lengths[i]);
  }
  std::printf("%s: %d episodes (%s policy): mean %.4f median %.4f\n", a.run_dir.c_str(), a.episodes,
              a.greedy ? "greedy" : "sampled", r.mean_return, r.median_return);
  if (const std::string m = runtime::milestones_text(r); !m.empty()) std::printf("milestones: %s\n", m.c_str());
  if (!a.video.empty()) std::printf("video: %s (%d frames)\n", a.video.c_str(), video_frames);
  if (!a.visits.empty()) {
    for (const auto& s : seen) {
      for (auto room : s) ++visits[room];
    }
    if (visits.empty()) throw_invalid_argument(model.config.env + " has no 'room' info to map");
    if (!cv::imwrite(a.visits,
                     runtime::draw_visit_map(visits, a.episodes, emu::make_env(model.config.env)->spec().room_map))) {
      throw_io(a.visits, "cannot write PNG");
    }
    std::printf("visits: %s (%zu rooms)\n", a.visits.c_str(), visits.size());
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "Evaluate a run's policy: returns, a video, a room-visit map");
  cmd->add_option("run_dir", a->run_dir,
                  "Run folder (config.json + checkpoint.xckpt) or model folder (xacktr export; e.g. models/...)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--episodes", a->episodes, "Episodes")->check(CLI::Range(1, 10000));
  cmd->add_option("--seed", a->seed, "Evaluation seed");
  cmd->add_flag("--greedy", a->greedy, "Most probable action instead of sampling");
  cmd->add_option("--video", a->video, "AVI of episode 0 (MJPG)");
  cmd->add_option("--visits", a->visits, "PNG room-visit map (envs with a 'room' info)");
  cmd->callback([a] { run_eval(*a); });
}

void add_export_command(CLI::App& app) {
  auto run_dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand(
      "export", "Write a run's final policy as a model folder (a few MB) that xacktr eval loads without the run");
  cmd->add_option("run_dir", *run_dir, "Run folder")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "Model folder to write (config.json, policy.xckpt, model.json)")->required();
  cmd->callback([run_dir, out] {
    runtime::export_run_model(*run_dir, *out);
    std::printf("wrote %s (config.json, policy.xckpt, model.json)\n", out->c_str());
  });
}

void add_plot_command(CLI::App& app) {
  auto run_dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("plot", "Draw a run's training curve (return vs frames) as PNG");
  cmd->add_option("run_dir", *run_dir, "Run folder")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "PNG file")->required();
  cmd->callback([run_dir, out] {
    runtime::plot_run(*run_dir, *out);
    std::printf("wrote %s\n", out->c_str());
  });
}

}  // namespace xacktr::cli
