// The K-FAC optimizer of ACKTR (Wu et al. 2017) on plain Eigen matrices, one entry per layer.
// It knows nothing of the network: per update the caller hands it
//   1. per layer, accumulate_statistics(): A-side rows (N*T x in_with_bias: inputs or im2col
//      patches, constant-1 bias column last) and G-side rows (N*T x out: gradients of the
//      per-example sampled log-likelihood w.r.t. the pre-activation outputs, from the sampled-
//      Fisher backward; see sampled_fisher.h). Live rollout only.
//   2. step(): the loss gradient per layer (out x in_with_bias, bias last; A2C + expert terms)
//      and the weights (same layout), which it updates in place.
// Update u (0-based) is a cold momentum-SGD step for u < cold_iterations, else a K-FAC step:
//   p = preconditioned gradient (see InverseMethod), s = min(1, sqrt(kl_clip / (lr^2 sum p.g))),
//   v <- m v + s p, w <- w - lr (1 - m) v            (lr linearly decayed if configured).
// Refresh schedule (deterministic): a refresh snapshots the factors at the start of update
// r = cold_iterations - lag + j * interval (r >= 0) and is used from update r + lag on. If a
// K-FAC step finds no preconditioner yet (cold_iterations < lag), one is computed inline.
// See docs/kfac.md.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "xacktr/core/binary_io.h"
#include "xacktr/kfac/config.h"
#include "xacktr/kfac/factors.h"
#include "xacktr/kfac/preconditioner.h"

namespace xacktr::kfac {

class RefreshWorker;
struct RefreshJob;

struct UpdateReport {
  enum class Kind : std::uint8_t { kColdSgd, kKfac, kSkipped };
  Kind kind = Kind::kSkipped;
  std::int64_t update_index = 0;      // index of this update (counts skipped ones too)
  float learning_rate = 0.0F;         // after decay
  float step_scale = 1.0F;            // K-FAC: the KL trust-region factor; cold: the gradient-norm clip factor
  double vfv = 0.0;                   // K-FAC: lr^2 sum p.g (the trust-region quadratic form)
  double gradient_norm = 0.0;         // global L2 norm of the raw gradient
  bool refreshed = false;             // a new preconditioner was installed for this update
  double refresh_wait_seconds = 0.0;  // time spent waiting for / computing refreshes (not a result)
  std::string skip_reason;            // kSkipped only
};

// Threading: single-threaded like Env (one thread at a time calls every method); it owns an
// internal RefreshWorker thread when background_refresh is on and refresh_lag_updates > 0, and
// accumulate_all_statistics() / step() run half their work on a short-lived helper thread when
// compute_threads is 2 (joined before they return).
class KfacOptimizer {
 public:
  // Throws kInvalidArgument on a bad config or shape.
  KfacOptimizer(std::vector<LayerShape> layers, KfacConfig config);
  ~KfacOptimizer();
  KfacOptimizer(const KfacOptimizer&) = delete;
  KfacOptimizer& operator=(const KfacOptimizer&) = delete;

  // Folds one batch of layer statistics into the running factors. batch_size = N (examples);
  // rows must be N * spatial_locations. Wrong shapes or a bias column other than 1 throw
  // kInvalidArgument. Non-finite data: logs a warning, returns false, changes nothing.
  bool accumulate_statistics(int layer, const Eigen::Ref<const RowMatrixXf>& a_rows,
                             const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size);

  // All layers at once (spans in layer order), the same result as accumulate_statistics per
  // layer; the layers are split into two fixed groups run on compute_threads threads. Shape
  // errors throw before anything changes; returns the number of layers whose batch was accepted
  // (a rejected layer is logged and unchanged, as above).
  int accumulate_all_statistics(std::span<const ConstMatrixView> a_rows, std::span<const ConstMatrixView> g_rows,
                                int batch_size);

  // One update of every layer's weights (spans in layer order), in place on column-major
  // out x in_with_bias matrices (the network's layout: no copies). Wrong count or shape throws
  // kInvalidArgument. A non-finite gradient or update skips the update (logged; weights,
  // momentum and statistics unchanged; the update counter and refresh schedule still advance).
  UpdateReport step(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights);
  // The same on row-major matrices (copies into column-major and back; tests and tools).
  UpdateReport step(std::span<const ConstMatrixView> gradients, std::span<MatrixView> weights);

  // Whether the caller should accumulate statistics before the next step(): true on updates
  // u with u % stats_interval_updates == 0 (u = update_count()). Advisory: accumulate_statistics
  // accepts batches at any time.
  [[nodiscard]] bool statistics_due() const noexcept { return update_count_ % config_.stats_interval_updates == 0; }

  // Recomputes the active preconditioner from the current factors, inline (tests, tools).
  // Returns false (keeping the old one) if that fails. A pending scheduled refresh is kept.
  bool refresh_now();
  // out = active preconditioner applied to `gradient` (no trust region, no momentum). Returns
  // false if there is no active preconditioner yet.
  bool precondition(int layer, const Eigen::Ref<const RowMatrixXf>& gradient, RowMatrixXf& out) const;

  [[nodiscard]] const std::vector<LayerShape>& layers() const noexcept { return layers_; }
  [[nodiscard]] const KfacConfig& config() const noexcept { return config_; }
  [[nodiscard]] InverseMethod inverse_method(int layer) const { return methods_.at(checked(layer)); }
  [[nodiscard]] const KroneckerFactors& factors(int layer) const { return factors_.at(checked(layer)); }
  [[nodiscard]] const Eigen::MatrixXf& velocity(int layer) const { return velocity_.at(checked(layer)); }
  [[nodiscard]] std::int64_t update_count() const noexcept { return update_count_; }
  [[nodiscard]] bool has_preconditioner() const noexcept { return active_ != nullptr; }
  // Blocks until a background refresh in flight (if any) is computed; it is still installed at
  // its scheduled update, so results are unchanged (benchmarks: no refresh work spills past this
  // call into what runs next).
  void finish_background_refresh() const { settle_pending(); }

  // Serializes everything a resumed run needs to continue bit-identically: counters, factors,
  // momentum, the active preconditioner and a scheduled one (waits for an in-flight background
  // refresh to finish; that does not change results). Layout: docs/kfac.md.
  void save_state(ByteWriter& out) const;
  // Restores a save_state blob written for the same layer shapes. Throws kBadInput naming the
  // problem (via the reader's source) and leaves the optimizer unchanged on failure.
  void load_state(ByteReader& in);
  // load_state in two phases, for callers that parse more after it and must commit everything
  // or nothing: stage_state parses and validates (throws kBadInput, changes nothing),
  // commit_state installs a staged state (does not throw for a staged state).
  struct StagedState;
  struct StagedStateDeleter {
    void operator()(StagedState* p) const noexcept;
  };
  using StagedStatePtr = std::unique_ptr<StagedState, StagedStateDeleter>;
  [[nodiscard]] StagedStatePtr stage_state(ByteReader& in) const;
  void commit_state(StagedStatePtr staged);

 private:
  struct Pending;
  [[nodiscard]] std::size_t checked(int layer) const;
  void check_statistics(std::size_t i, const Eigen::Ref<const RowMatrixXf>& a_rows,
                        const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size) const;
  // Layer i's decay schedule, A row stride and A split, for its KroneckerFactors folds.
  [[nodiscard]] KroneckerFactors::FoldSettings fold_settings(std::size_t i) const;
  bool fold_statistics(std::size_t i, const Eigen::Ref<const RowMatrixXf>& a_rows,
                       const Eigen::Ref<const RowMatrixXf>& g_rows, int batch_size, Eigen::MatrixXf& scratch,
                       std::string* reason);
  [[nodiscard]] bool is_request_point(std::int64_t u) const;
  std::unique_ptr<RefreshJob> make_job(std::int64_t consume_at) const;
  PreconditionerSet compute_from_current() const;
  bool install(PreconditionerSet set, const char* what);
  void process_schedule(UpdateReport& report);
  void settle_pending() const;
  // The parts of step().
  void check_step_shapes(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights) const;
  [[nodiscard]] float learning_rate_at(std::int64_t u, bool cold) const;
  UpdateReport cold_step(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights,
                         UpdateReport report);
  void precondition_into_scratch(std::span<const ColConstMatrixView> gradients, bool parallel);
  UpdateReport kfac_step(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights,
                         UpdateReport report);
  template <typename HalfPasses>
  std::optional<std::string> trust_region(std::span<const ColConstMatrixView> gradients, HalfPasses& half_passes,
                                          UpdateReport& report) const;

  std::vector<LayerShape> layers_;
  KfacConfig config_;
  std::vector<InverseMethod> methods_;
  std::vector<std::string> names_;
  std::vector<KroneckerFactors> factors_;
  std::vector<Eigen::MatrixXf> velocity_;
  std::int64_t update_count_ = 0;
  std::int64_t kfac_steps_ = 0;  // committed K-FAC (not cold) updates
  std::unique_ptr<PreconditionerSet> active_;
  mutable std::unique_ptr<Pending> pending_;  // mutable: save_state settles an in-flight job
  // The last finished job, its buffers reused by the next make_job (learner thread only).
  mutable std::unique_ptr<RefreshJob> spare_job_;
  std::unique_ptr<RefreshWorker> worker_;
  // Scratch (no state): reused buffers for statistics and preconditioning.
  std::vector<int> stats_group_;                // statistics group (0 or 1) of each layer, -1: the split layer
  std::size_t stats_split_layer_ = 0;           // the costliest layer: its A update is cut in two parts
  Eigen::Index stats_split_column_ = 0;         // where (KroneckerFactors::FoldSettings::a_split)
  std::vector<int> apply_group_;                // step: apply group (0 or 1) of exact-damping layers, -1 factored
  std::vector<Eigen::MatrixXf> apply_scratch_;  // per layer: scratch of the grouped applies
  Eigen::MatrixXf stats_scratch_[2];            // one per statistics group
  std::vector<Eigen::MatrixXf> update_scratch_;
  Eigen::MatrixXf work_scratch_;
};

}  // namespace xacktr::kfac
