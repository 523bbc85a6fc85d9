// Where the trainer's rollouts come from. The trainer's run loop (paper, Algorithm 1) asks an
// ExperienceSource for one rollout of T steps of N envs per update, acting with the policy it
// passes in; it never sees envs, actor threads or how the steps are made. Implementations:
//   - ActorPoolSource (actor_pool_source.h): N in-process envs stepped by actor threads;
//   - a rank of a multi-process run (its slice of the envs) or a vector env driven from Python
//     plug in the same way: the trainer builds the source through TrainerHooks::experience_source.
// Usage (the trainer's inference thread):
//   source.collect(rollout, policy, episodes);           // T policy calls, T env steps
//   source.save_state(writer) / source.load_state(reader) // between rollouts, in checkpoints
// Threading: every member function from the one thread that drives the source (the trainer's
// inference thread), except busy_seconds() (any thread: health reports).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "xacktr/core/binary_io.h"
#include "xacktr/runtime/episode_record.h"
#include "xacktr/runtime/rollout.h"

namespace xacktr::runtime {

// What a source acts with: the policy forward at batch num_envs() on the driving thread.
class ActingPolicy {
 public:
  virtual ~ActingPolicy() = default;
  // `obs` holds values.size() observations, batch-major. Writes V(obs) into `values`; when
  // `actions` is non-empty (values.size() entries), also samples one action per observation.
  virtual void act(std::span<const std::uint8_t> obs, std::span<float> values, std::span<std::int32_t> actions) = 0;
};

// Receives every training episode as it ends (on the driving thread), EpisodeRecord::frames set.
using EpisodeSink = std::function<void(const EpisodeRecord&)>;

class ExperienceSource {
 public:
  virtual ~ExperienceSource() = default;

  [[nodiscard]] virtual int num_envs() const = 0;
  // Bytes of one (preprocessed, stacked) observation.
  [[nodiscard]] virtual std::size_t observation_bytes() const = 0;
  // Content hash of the game the envs run (the level or cartridge): evaluations check it.
  [[nodiscard]] virtual std::uint64_t content_hash() const = 0;

  // Acts r.steps steps of every env into `r` (allocated for num_envs() x observation_bytes();
  // the caller sets r.index and r.policy_version): obs, actions and values from `policy`, the
  // rewards and dones the envs gave, the bootstrap values of the observations after the last
  // step. `frames_before` is the run's frame counter at the rollout's start; every episode that
  // ends goes to `episodes` with frames = the counter after its step. The next collect()
  // continues from the envs' current states.
  virtual void collect(Rollout& r, ActingPolicy& policy, std::int64_t frames_before, const EpisodeSink& episodes) = 0;

  // Threads that step envs for this source besides the driving thread (0: the driving thread
  // steps them all inside collect()).
  [[nodiscard]] virtual int threads() const = 0;
  // Per stepping share, seconds spent stepping envs since construction: threads() entries, one
  // per thread, preceded by the driving thread's own when it steps a share inside collect()
  // (always with 0 threads). Any thread.
  [[nodiscard]] virtual std::vector<double> busy_seconds() const = 0;
  // Seconds the driving thread spent inside collect() waiting for (or doing) env steps, since
  // construction: collect()'s time minus the policy calls.
  [[nodiscard]] virtual double stepping_seconds() const = 0;

  // The envs' states (episode counters included) as a checkpoint carries them; between
  // collect() calls. load_state reads what save_state of a source built from the same config
  // wrote; Error(kBadInput) from `r` for anything else (the source may then be partly restored:
  // the caller discards it).
  virtual void save_state(ByteWriter& w) const = 0;
  virtual void load_state(ByteReader& r) = 0;
};

}  // namespace xacktr::runtime
