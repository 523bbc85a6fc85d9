#include "xacktr/runtime/rank_source.h"

#include <algorithm>
#include <limits>
#include <string>

#include "xacktr/core/error.h"

namespace xacktr::runtime {
namespace {

// EpisodeRecord on the wire (little-endian, fixed fields).
void put_episode(ByteWriter& w, const EpisodeRecord& e) {
  w.put(static_cast<std::int32_t>(e.env_index));
  w.put(e.episode_index);
  w.put(e.episode_return);
  w.put(static_cast<std::int32_t>(e.length_steps));
  w.put(static_cast<std::uint8_t>(e.truncated ? 1 : 0));
  w.put(static_cast<std::int32_t>(e.cells_visited));
  w.put(e.milestones);
  w.put(e.frames);
}

EpisodeRecord get_episode(ByteReader& r) {
  EpisodeRecord e;
  e.env_index = r.get<std::int32_t>();
  e.episode_index = r.get<std::int64_t>();
  e.episode_return = r.get<double>();
  e.length_steps = r.get<std::int32_t>();
  e.truncated = r.get<std::uint8_t>() != 0;
  e.cells_visited = r.get<std::int32_t>();
  e.milestones = r.get<std::uint32_t>();
  e.frames = r.get<std::int64_t>();
  return e;
}

std::string rank_name(int r) { return "rank " + std::to_string(r); }

}  // namespace

RankSource::RankSource(std::unique_ptr<ExperienceSource> inner, Communicator& ranks)
    : inner_(std::move(inner)), ranks_(ranks) {
  std::vector<std::uint8_t> mine;
  ByteWriter w(mine);
  w.put(inner_->content_hash());
  w.put(static_cast<std::uint64_t>(inner_->observation_bytes()));
  const Gathered all = ranks_.all_gather(mine);
  for (int r = 1; r < all.ranks(); ++r) {
    if (std::ranges::equal(all.part(r), all.part(0))) continue;
    throw_invalid_argument(rank_name(r) +
                           "'s envs run other content or observations than rank 0's: every host "
                           "needs the same level or cartridge files and the same preprocessing");
  }
}

void RankSource::collect(Rollout& r, ActingPolicy& policy, std::int64_t frames_before, const EpisodeSink& episodes) {
  finished_.clear();
  inner_->collect(r, policy, frames_before, [this](const EpisodeRecord& e) { finished_.push_back(e); });
  std::vector<std::uint8_t> mine;
  ByteWriter w(mine);
  for (const EpisodeRecord& e : finished_) put_episode(w, e);
  const Gathered all = ranks_.all_gather(mine);
  for (int rank = 0; rank < all.ranks(); ++rank) {
    ByteReader in(all.part(rank), rank_name(rank) + "'s episodes");
    while (in.remaining() > 0) {
      const EpisodeRecord e = get_episode(in);
      if (episodes) episodes(e);
    }
  }
}

void RankSource::save_state(ByteWriter& w) const {
  std::vector<std::uint8_t> mine;
  ByteWriter own(mine);
  inner_->save_state(own);
  const Gathered all = ranks_.all_gather(mine);
  for (int rank = 0; rank < all.ranks(); ++rank) {
    w.put(static_cast<std::uint32_t>(all.part(rank).size()));
    w.put_bytes(all.part(rank));
  }
}

void RankSource::load_state(ByteReader& r) {
  const auto count = static_cast<std::uint32_t>(ranks_.size());
  std::span<const std::uint8_t> own;
  for (std::uint32_t k = 0; k < count; ++k) {
    const auto size = r.get<std::uint32_t>();
    const auto blob = r.get_bytes(size, rank_name(static_cast<int>(k)) + "'s envs");
    if (k == static_cast<std::uint32_t>(ranks_.rank())) own = blob;
  }
  ByteReader in(own, r.source() + " (" + rank_name(ranks_.rank()) + "'s envs)");
  inner_->load_state(in);
  in.expect_end();
}

}  // namespace xacktr::runtime
