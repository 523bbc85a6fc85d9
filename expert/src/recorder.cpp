#include "xacktr/expert/recorder.h"
#include "xacktr/emu/wrapper.h"

#include "xacktr/core/error.h"
#include "xacktr/expert/dataset_io.h"

namespace xacktr::expert {

Recorder::Recorder(DatasetMeta meta, const EnvMaker& maker) {
  dataset_.meta = std::move(meta);
  validate_dataset(dataset_, "recorder");
  env_ = make_dataset_env(dataset_.meta, "recorder (" + dataset_.meta.env_name + ")", maker);
}

void Recorder::begin_episode(std::uint64_t seed, std::string source) {
  current_ = Trajectory{};
  current_.seed = seed;
  current_.source = std::move(source);
  env_->reset(seed);
  in_episode_ = true;
  capture_observation();
}

void Recorder::capture_observation() {
  // Called with the env showing observation index current_.steps().
  const std::size_t i = current_.steps();
  if (i % dataset_.meta.frame_hash_interval_steps == 0)
    current_.frame_hashes.push_back(observation_hash(env_->frame()));
  if (i % dataset_.meta.checkpoint_interval_steps == 0)
    current_.core_snapshots.push_back(emu::innermost(*env_).snapshot());
}

emu::StepResult Recorder::step(int action) {
  if (!in_episode_) throw_invalid_argument("recorder: step outside an episode (call begin_episode)");
  if (current_.ended_terminal()) throw_invalid_argument("recorder: step after the terminal step (keep or discard)");
  if (action < 0 || action >= dataset_.meta.num_actions) {
    throw_invalid_argument("recorder: action " + std::to_string(action) + " out of range 0.." +
                           std::to_string(dataset_.meta.num_actions - 1));
  }
  const emu::StepResult r = env_->step(action);
  std::uint8_t flags = 0;
  if (r.terminal) flags |= kStepTerminal;
  if (r.truncated) flags |= kStepTruncated;
  if (r.life_lost) flags |= kStepLifeLost;
  current_.actions.push_back(static_cast<std::uint8_t>(action));
  current_.rewards.push_back(r.reward);
  current_.flags.push_back(flags);
  capture_observation();
  return r;
}

std::size_t Recorder::keep() {
  if (!in_episode_) throw_invalid_argument("recorder: keep outside an episode");
  if (current_.steps() == 0) throw_invalid_argument("recorder: cannot keep an episode without steps");
  // The final observation is always hashed (frame_hash_steps): add it unless it fell on the grid.
  if ((current_.steps() % dataset_.meta.frame_hash_interval_steps) != 0) {
    current_.frame_hashes.push_back(observation_hash(env_->frame()));
  }
  dataset_.trajectories.push_back(std::move(current_));
  current_ = Trajectory{};
  in_episode_ = false;
  return dataset_.trajectories.size() - 1;
}

void Recorder::discard() noexcept {
  current_ = Trajectory{};
  in_episode_ = false;
}

void Recorder::save(const std::filesystem::path& path) const { write_dataset(path, dataset_); }

}  // namespace xacktr::expert
