// One finished training episode, as actor pools and experience sources report it.
#pragma once

#include <cstdint>

namespace xacktr::runtime {

struct EpisodeRecord {
  int env_index = 0;
  std::int64_t episode_index = 0;  // per env, from 0
  double episode_return = 0.0;
  int length_steps = 0;  // agent steps
  bool truncated = false;
  // Distinct rooms or maze cells the episode visited, its first observation included
  // (VisitCounter, visit_counter.h; 0 for an env with neither).
  int cells_visited = 0;
  // Bit m: the episode reached milestone m of its env (EnvSpec::milestones, read after its last
  // step; emu::reached_milestones), and had not at its start (an expert state reset may start
  // past some: those are not counted).
  std::uint32_t milestones = 0;
  // The run's frame counter when the episode ended: all envs' raw frames acted so far. Filled in
  // by an ExperienceSource; 0 from a bare ActorPool.
  std::int64_t frames = 0;
};

}  // namespace xacktr::runtime
