// One rank's experience source in a data-parallel run (communicator.h): it wraps the rank's own
// source (its slice of the run's envs) and makes what leaves it the same on every rank:
//   - collect(): the rank's rollout is its own, but every rank's finished episodes are
//     all-gathered and passed to the sink in rank order, so episode counts, recent returns and
//     on_episode hooks see the whole run on every rank;
//   - save_state(): every rank's state, gathered in rank order (per rank a u32 length and the
//     inner source's blob); load_state() takes its own rank's part. The blob holds as many parts
//     as the run has ranks: the checkpoint that carries it records the rank count and refuses
//     another (train_checkpoint.h);
//   - construction checks that every rank runs the same game (content hash) with the same
//     observation size, else Error(kInvalidArgument) naming the first rank that differs.
// Collective: every rank calls construction, collect(), save_state() and load_state() in the
// same order.
// Threading: as ExperienceSource; `ranks` is used on the driving thread only.
#pragma once

#include <memory>

#include "xacktr/runtime/communicator.h"
#include "xacktr/runtime/experience_source.h"

namespace xacktr::runtime {

class RankSource final : public ExperienceSource {
 public:
  RankSource(std::unique_ptr<ExperienceSource> inner, Communicator& ranks);

  [[nodiscard]] int num_envs() const override { return inner_->num_envs(); }
  [[nodiscard]] std::size_t observation_bytes() const override { return inner_->observation_bytes(); }
  [[nodiscard]] std::uint64_t content_hash() const override { return inner_->content_hash(); }
  void collect(Rollout& r, ActingPolicy& policy, std::int64_t frames_before, const EpisodeSink& episodes) override;
  [[nodiscard]] int threads() const override { return inner_->threads(); }
  [[nodiscard]] std::vector<double> busy_seconds() const override { return inner_->busy_seconds(); }
  [[nodiscard]] double stepping_seconds() const override { return inner_->stepping_seconds(); }
  void save_state(ByteWriter& w) const override;
  void load_state(ByteReader& r) override;

 private:
  std::unique_ptr<ExperienceSource> inner_;
  Communicator& ranks_;
  std::vector<EpisodeRecord> finished_;
};

}  // namespace xacktr::runtime
