// KfacOptimizer's state: save_state, stage_state / commit_state, load_state (layout in
// docs/kfac.md, "State").
#include <memory>
#include <string>
#include <utility>

#include "pending.h"
#include "xacktr/core/error.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/kfac/refresh_worker.h"

namespace xacktr::kfac {
namespace {

// 2: velocity in column-major order; 3: low-rank A preconditioner records (method 2);
// 4: factored records hold the dense damped G inverse, low-rank records their Ritz basis;
// 5: each layer's factors carry their lazy-decay scale (f64). Version 4 is still read (scale 1).
constexpr std::uint32_t kStateVersion = 5;
constexpr std::uint32_t kOldestReadableVersion = 4;

std::string shape_text(int in, int out, int locations) {
  return std::to_string(in) + "x" + std::to_string(out) + "@" + std::to_string(locations);
}

}  // namespace

void KfacOptimizer::save_state(ByteWriter& out) const {
  settle_pending();
  out.put(kStateVersion);
  out.put(static_cast<std::uint32_t>(layers_.size()));
  for (const auto& s : layers_) {
    out.put(static_cast<std::uint8_t>(s.kind));
    out.put(static_cast<std::int32_t>(s.in_with_bias));
    out.put(static_cast<std::int32_t>(s.out));
    out.put(static_cast<std::int32_t>(s.spatial_locations));
  }
  out.put(static_cast<std::int64_t>(update_count_));
  out.put(static_cast<std::int64_t>(kfac_steps_));
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    factors_[i].save(out);
    out.put_array(std::span<const float>(velocity_[i].data(), static_cast<std::size_t>(velocity_[i].size())));
  }
  out.put(static_cast<std::uint8_t>(active_ ? 1 : 0));
  if (active_) {
    for (const auto& p : active_->layers) p.save(out);
  }
  out.put(static_cast<std::uint8_t>(pending_ ? 1 : 0));
  if (pending_) {
    out.put(static_cast<std::int64_t>(pending_->consume_at));
    out.put(static_cast<std::uint8_t>(pending_->result->ok ? 1 : 0));
    if (pending_->result->ok) {
      for (const auto& p : pending_->result->layers) p.save(out);
    } else {
      out.put_string(pending_->result->failure);
    }
  }
}

struct KfacOptimizer::StagedState {
  std::int64_t update_count = 0;
  std::int64_t kfac_steps = 0;
  std::vector<KroneckerFactors> factors;
  std::vector<Eigen::MatrixXf> velocity;
  std::unique_ptr<PreconditionerSet> active;
  std::unique_ptr<Pending> pending;
};

void KfacOptimizer::StagedStateDeleter::operator()(StagedState* p) const noexcept { delete p; }

void KfacOptimizer::load_state(ByteReader& in) { commit_state(stage_state(in)); }

KfacOptimizer::StagedStatePtr KfacOptimizer::stage_state(ByteReader& in) const {
  const std::size_t version_at = in.position();
  const auto version = in.get<std::uint32_t>();
  if (version < kOldestReadableVersion || version > kStateVersion) {
    throw_bad_input(in.source(), "at byte " + std::to_string(version_at) + ": kfac state version " +
                                     std::to_string(version) + ", this build reads only versions " +
                                     std::to_string(kOldestReadableVersion) + " to " + std::to_string(kStateVersion) +
                                     (version < kStateVersion ? " (an older checkpoint; start a new run)" : ""));
  }
  const auto count = in.get<std::uint32_t>();
  if (count != layers_.size()) {
    in.fail("kfac state has " + std::to_string(count) + " layers, the optimizer " + std::to_string(layers_.size()));
  }
  for (const auto& s : layers_) {
    const auto kind = in.get<std::uint8_t>();
    const auto a = in.get<std::int32_t>();
    const auto g = in.get<std::int32_t>();
    const auto t = in.get<std::int32_t>();
    if (kind != static_cast<std::uint8_t>(s.kind) || a != s.in_with_bias || g != s.out || t != s.spatial_locations) {
      in.fail("kfac state layer '" + s.name + "' has shape " + shape_text(a, g, t) + ", the optimizer " +
              shape_text(s.in_with_bias, s.out, s.spatial_locations));
    }
  }
  // Bounded well below the type's maximum: step() counts on from it (INT64_MAX + 1 overflows).
  const auto update_count = in.get_in_range<std::int64_t>(0, std::int64_t{1} << 62U, "kfac update count");
  const auto kfac_steps = in.get_in_range<std::int64_t>(0, update_count, "kfac step count");
  std::vector<KroneckerFactors> factors = factors_;
  std::vector<Eigen::MatrixXf> velocity = velocity_;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    factors[i].load(in, version);
    const std::size_t at = in.position();
    in.get_array(std::span<float>(velocity[i].data(), static_cast<std::size_t>(velocity[i].size())), "velocity");
    if (!velocity[i].allFinite()) in.fail("non-finite velocity (record at byte " + std::to_string(at) + ")");
  }
  auto read_set = [&]() {
    auto set = std::make_unique<PreconditionerSet>();
    set->layers.resize(layers_.size());
    for (std::size_t i = 0; i < layers_.size(); ++i)
      set->layers[i].load(in, layers_[i].in_with_bias, layers_[i].out, config_.low_rank_g_tolerance);
    set->ok = true;
    return set;
  };
  std::unique_ptr<PreconditionerSet> active;
  if (in.get_in_range<std::uint8_t>(0, 1, "active preconditioner flag") == 1) active = read_set();
  std::unique_ptr<Pending> pending;
  if (in.get_in_range<std::uint8_t>(0, 1, "pending preconditioner flag") == 1) {
    pending = std::make_unique<Pending>();
    pending->consume_at = in.get_in_range<std::int64_t>(update_count, INT64_MAX, "pending refresh update");
    if (in.get_in_range<std::uint8_t>(0, 1, "pending refresh ok flag") == 1) {
      pending->result = read_set();
    } else {
      pending->result = std::make_unique<PreconditionerSet>();
      pending->result->failure = in.get_string();
    }
  }
  StagedStatePtr staged(new StagedState);
  staged->update_count = update_count;
  staged->kfac_steps = kfac_steps;
  staged->factors = std::move(factors);
  staged->velocity = std::move(velocity);
  staged->active = std::move(active);
  staged->pending = std::move(pending);
  return staged;
}

void KfacOptimizer::commit_state(StagedStatePtr staged) {
  if (!staged) throw_invalid_argument("kfac commit_state: no staged state");
  // An in-flight background job of the old state is discarded.
  if (pending_ && pending_->in_flight) (void)worker_->take();
  update_count_ = staged->update_count;
  kfac_steps_ = staged->kfac_steps;
  factors_ = std::move(staged->factors);
  velocity_ = std::move(staged->velocity);
  active_ = std::move(staged->active);
  pending_ = std::move(staged->pending);
}

}  // namespace xacktr::kfac
