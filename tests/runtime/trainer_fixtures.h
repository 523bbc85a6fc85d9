// Shared by the trainer tests: a small but complete run configuration on the fake env, its hooks,
// and a helper that trains and returns the final parameters.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "fake_env.h"
#include "xacktr/runtime/trainer.h"

namespace xacktr::runtime {

// ThreadSanitizer slows the network math about 20x: fewer updates there (the threading is the same).
#if defined(__SANITIZE_THREAD__)
constexpr int kUpdates = 3;
#else
constexpr int kUpdates = 6;
#endif

inline std::filesystem::path temp_run(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("xacktr_train_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

// A small but complete configuration: the paper's network on 4x36x36 observations of a cheap env.
inline TrainConfig small_config(const std::string& name, int updates) {
  TrainConfig c;
  c.env = "fake:pattern";
  c.out_dir = temp_run(name);
  c.num_envs = 4;
  c.rollout_steps = 5;
  c.preprocess.frame_skip = 2;
  c.preprocess.width = 36;
  c.preprocess.height = 36;
  c.total_frames = static_cast<std::int64_t>(updates) * c.frames_per_update();
  c.nn_threads = 1;
  c.kfac.cold_iterations = 2;
  c.kfac.refresh_interval_updates = 2;
  c.kfac.refresh_lag_updates = 1;
  // 3 of the 20 samples in the statistics: the subset path and its Rng, which resumes must
  // reproduce (the default floor of 32 would take the whole rollout).
  c.kfac.stats_sample_fraction = 0.125F;
  c.kfac.stats_min_samples = 1;
  c.log_interval_updates = 1;
  c.checkpoint_interval_updates = 1000;
  c.progress_bar = false;
  c.expert_batch = 8;
  c.fc_units = 32;
  return c;
}

inline TrainerHooks fake_hooks(bool with_expert, int reward_action = 1) {
  TrainerHooks hooks;
  hooks.make_core_env = [reward_action](int i) {
    return std::make_unique<testing::FakeEnv>(36, 36, 17 + 3 * i, 0, 4, reward_action);
  };
  if (with_expert) {
    hooks.expert_source =
        std::make_unique<SyntheticExpertSource>(emu::FrameSpec{36, 36, 4, emu::PixelLayout::kPlanar}, 4, 1000);
  }
  return hooks;
}

inline std::vector<float> train(TrainConfig c, bool with_expert, bool resume = false, int reward_action = 1) {
  Trainer trainer(std::move(c), fake_hooks(with_expert, reward_action), resume);
  (void)trainer.run();
  const auto p = trainer.params();
  return {p.begin(), p.end()};
}

}  // namespace xacktr::runtime
