// Layer shapes and configuration of the K-FAC (ACKTR) optimizer. Every number of the algorithm
// is a field here with its default and where the default comes from (docs/kfac.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

namespace xacktr::kfac {

// Row-major float matrices are the exchange format with the network: one row per example (and
// per spatial location for conv layers), weights and gradients as (out x (in + 1)) with the bias
// as the last column.
using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstMatrixView = Eigen::Map<const RowMatrixXf>;
using MatrixView = Eigen::Map<RowMatrixXf>;
// Column-major out x in_with_bias layer matrices (the network's own parameter layout): the
// zero-copy step() entry point.
using ColConstMatrixView = Eigen::Map<const Eigen::MatrixXf>;
using ColMatrixView = Eigen::Map<Eigen::MatrixXf>;

enum class LayerKind : std::uint8_t { kFullyConnected = 0, kConv = 1 };

// How a layer's damped Kronecker-factored Fisher is inverted (docs/kfac.md, "Design choice").
enum class InverseMethod : std::uint8_t {
  // Eigendecompositions A = Q_A diag(e_A) Q_A^T, G = Q_G diag(e_G) Q_G^T (eigenvalues clipped at
  // zero); update Q_G ((Q_G^T dW Q_A) / (e_G e_A^T + eps)) Q_A^T: the exact solve of
  // (A (x) G + eps I) vec(U) = vec(dW). Baselines' default.
  kEigenExactDamping = 0,
  // Cholesky factors of A + pi sqrt(eps) I and G + sqrt(eps)/pi I with
  // pi = sqrt((tr A / dim A) / (tr G / dim G)); update (G + ..)^-1 dW (A + ..)^-1. Factored
  // Tikhonov damping (Martens & Grosse 2015; Baselines' factored_damping=True; KFAC-JAX):
  // an approximation of the exact damped solve that adds sqrt(eps)(pi e_G + e_A / pi) to every
  // eigenvalue product. About 17x cheaper to refresh and 2x cheaper to apply for the fc layer.
  kCholeskyFactoredDamping = 1,
  // kCholeskyFactoredDamping with the A side's damped inverse approximated at refresh time:
  // A ~ U diag(theta) U^T + diag(r) (the top low_rank_a_rank eigenpairs from a randomized subspace
  // iteration, r the residual diagonal clipped at 0), inverted exactly by Woodbury as
  // D^-1 - W W^T with D = diag(r) + pi sqrt(eps) I. Per update two GEMMs (out x in x rank)
  // replace two in-wide triangular solves. An approximation of kCholeskyFactoredDamping:
  // docs/kfac.md, "Low-rank A side", gives its measured accuracy.
  kLowRankFactoredDamping = 2,
};

// Randomized low-rank approximation of a factored-damping layer's A factor
// (kLowRankFactoredDamping; KfacConfig::low_rank_* fields).
struct LowRankOptions {
  int rank = 256;                      // eigenpairs kept
  int oversampling = 32;               // extra sketch columns (sketch width = rank + oversampling)
  int power_iterations = 1;            // subspace iterations after the first sketch
  std::uint64_t seed = 0x5EEDF00DULL;  // Gaussian test matrix (fixed: refreshes are deterministic)
  // Start each refresh after the first from the previous refresh's Ritz basis and do one subspace
  // iteration (2 products instead of power_iterations + 2).
  bool warm_start = true;
  // Factored methods: the G side's damped inverse is truncated to the eigenpairs that matter
  // (LayerPreconditioner::g_v) when every other eigenvalue of it is within this relative error of
  // one shared value and that keeps at most a third of them; 0 = always the dense inverse.
  float g_tolerance = 0.02F;
};

struct LayerShape {
  LayerKind kind = LayerKind::kFullyConnected;
  int in_with_bias = 0;       // inputs (conv: kernel_h * kernel_w * in_channels) + 1 for the bias
  int out = 0;                // outputs (conv: output channels)
  int spatial_locations = 1;  // conv: output height * width; fully connected: 1
  std::string name;           // for log messages and state validation
};

struct KfacConfig {
  // Learning rate alpha. Paper: 0.125; OpenAI Baselines' ACKTR: 0.25.
  float learning_rate = 0.125F;
  // Momentum m. K-FAC updates follow Baselines: v <- m v + u, w <- w - lr (1 - m) v.
  float momentum = 0.9F;
  // Trust region: the preconditioned update is scaled by min(1, sqrt(kl_clip / (lr^2 sum p.g))).
  float kl_clip = 0.001F;
  // Tikhonov damping eps added to the Kronecker-factored Fisher.
  float damping = 0.01F;
  // Running-average decay of the factors once the plain-averaging phase is over.
  float stats_decay = 0.99F;
  // Number of initial updates done as plain momentum SGD (Baselines: cold_iter = 10). The first
  // max(1, cold_iterations) statistics batches of each layer are averaged plainly (equal weights).
  int cold_iterations = 10;
  // Learning rate of the cold SGD updates; unset = learning_rate (Baselines' heuristic).
  std::optional<float> cold_learning_rate;
  // Global gradient-norm clip of the cold SGD updates (Baselines: max_grad_norm = 0.5); <= 0: off.
  float cold_max_grad_norm = 0.5F;
  // The preconditioner (eigenbases / Cholesky factors) is recomputed every this many updates.
  int refresh_interval_updates = 10;
  // A refresh requested at update k is used from update k + lag on (0 <= lag <= interval). With
  // lag 0 it is computed inline and used at once; with lag > 0 it may run in the background.
  // The first preconditioner is computed inline at update cold_iterations (from the statistics
  // of updates 0..cold_iterations); scheduled refreshes are installed at cold + j * interval.
  int refresh_lag_updates = 10;
  // Compute lagged refreshes on a background thread (results are bit-identical either way).
  bool background_refresh = true;
  // The background refresh thread runs this many nice levels below the learner (Linux
  // setpriority on the thread; capped at 19; 0 = the same priority). Default 10: on a box whose
  // cores the learner keeps busy, the refresh then runs in the learner's serial gaps instead of
  // slowing its parallel phases (docs/kfac.md, "Refresh thread priority"). On a box loaded by
  // other processes a niced refresh can finish late; the learner then waits for it at its
  // consumption update (UpdateReport::refresh_wait_seconds): use 0 there.
  int refresh_thread_nice = 10;
  // Layers whose larger Kronecker factor has dimension <= this use kEigenExactDamping, larger
  // ones kCholeskyFactoredDamping. Default 1024: only the 3137-input fc layer of the paper's net
  // is factored. Use a huge value for exact damping everywhere, 0 for factored everywhere.
  int eigen_max_dim = 1024;
  // Factored-damping layers (above eigen_max_dim) approximate their A side's damped inverse by
  // this many eigenpairs plus the residual diagonal (kLowRankFactoredDamping) when
  // low_rank_a_rank + low_rank_oversampling < in_with_bias; 0 = off (exact Cholesky solves).
  // Default 256 of the fc layer's 3137: per update 2 GEMMs 512 x 3137 x 256 instead of two
  // triangular solves 512 x 3137 x 3137 (docs/kfac.md, "Low-rank A side", for its accuracy).
  int low_rank_a_rank = 256;
  // Extra columns of the randomized sketch (range finder oversampling p).
  int low_rank_oversampling = 32;
  // Subspace (power) iterations q of the range finder: q + 2 products A x (n x (rank + p)).
  int low_rank_power_iterations = 1;
  // Refreshes after the first start the range finder from the previous refresh's Ritz basis (the
  // factors change slowly: decay 0.99, 10 updates between refreshes) and do one subspace
  // iteration, 2 products instead of low_rank_power_iterations + 2 (docs/kfac.md, "Warm start").
  // The basis is part of the optimizer state, so resumed runs stay bit-identical.
  bool low_rank_warm_start = true;
  // Factored-damping layers: relative tolerance of the truncated G-side damped inverse
  // (LowRankOptions::g_tolerance; 0 = dense). Default 0.02: on a live fc layer it kept 117 of 512
  // eigenpairs, so the G side cost two 512 x 3137 x 117 GEMMs instead of one 512 x 3137 x 512, at
  // 0.65 % more error on Fisher-distributed gradients (docs/kfac.md, "Truncated G side").
  float low_rank_g_tolerance = 0.02F;
  // Statistics cost (docs/kfac.md, "Statistics subsampling"). The factors are expectations, so
  // any unbiased subset of the rollout estimates them; the running average (window ~1 / (1 -
  // stats_decay) = 100 batches) then averages the extra noise away.
  //
  // Fraction of the rollout's examples that go through the sampled-Fisher pass and into the
  // statistics (drawn without replacement by the caller, see choose_statistics_samples). 1 = the
  // whole rollout (Baselines). Default 0.0625: 40 of the paper's 640 samples per update, still
  // 4,000 examples per averaging window (more than the fc layer's 3,137 inputs); learning runs
  // with 0.0625, 0.125 and 1 are compared in docs/kfac.md.
  float stats_sample_fraction = 0.0625F;
  // At least this many examples per statistics batch (all of a smaller rollout): the estimate's
  // noise is set by the count, not the fraction, and a tiny rollout (20 samples in the tests)
  // would otherwise give 1 per update. Default 32: below the paper batch's 40, so at the
  // default fraction it only raises rollouts under 504 samples.
  int stats_min_samples = 32;
  // Conv layers only: the A factor is estimated from every stride-th patch row (rows offset,
  // offset + stride, ... with offset = statistics batches so far mod stride), scaled by the rows
  // actually used; G keeps every location (it is cheap). 1 = every location. Default 4: the conv
  // A covariances (257/513/577 wide over 400/81/49 locations per example) are most of the
  // statistics' cost; neighbouring patches overlap heavily, so every 4th still sees every pixel.
  int stats_conv_location_stride = 4;
  // Conv layers only: at most this many patch rows per example go into A; a layer with more
  // output locations raises its stride to ceil(locations / this) (statistics_location_stride).
  // Default 64 caps conv1 of the paper's net (400 locations, 257-wide A) at stride 7, 58 rows
  // per example: 4,640 rows per batch, still 18 per A dimension, where conv2 and conv3 get 3.2
  // and 1.7 at stride 4. conv1's A was the largest statistics term.
  int stats_conv_max_locations = 64;
  // Statistics are accumulated on updates u with u % stats_interval_updates == 0 (Baselines'
  // stats accumulation period; KFAC-JAX's covariance update period). 1 = every update.
  int stats_interval_updates = 1;
  // Threads of the statistics (layers split into two fixed groups) and of the factored-damping
  // preconditioning (the gradient split into two fixed halves): 1 or 2. The split does not depend
  // on this value, so results are bit-identical for 1 and 2.
  int compute_threads = 2;
  // Linear learning-rate decay to 0 over this many updates (Baselines' 'linear' schedule);
  // 0 = constant learning rate.
  std::int64_t lr_decay_updates = 0;

  // Throws xacktr::Error(kInvalidArgument) naming the first bad field.
  void validate() const;
  [[nodiscard]] float effective_cold_learning_rate() const { return cold_learning_rate.value_or(learning_rate); }
  [[nodiscard]] LowRankOptions low_rank_options() const {
    LowRankOptions o;
    o.rank = low_rank_a_rank;
    o.oversampling = low_rank_oversampling;
    o.power_iterations = low_rank_power_iterations;
    o.warm_start = low_rank_warm_start;
    o.g_tolerance = low_rank_g_tolerance;
    return o;
  }
};

// Number of examples a batch of `batch` contributes to the statistics: round(fraction * batch),
// at least min(min_samples, batch), at least 1 and at most batch.
[[nodiscard]] int statistics_sample_count(int batch, float fraction, int min_samples = 1);
// The same with the config's stats_sample_fraction and stats_min_samples.
[[nodiscard]] int statistics_sample_count(int batch, const KfacConfig& config);

// The A-side row stride of a layer's statistics: 1 for fully connected layers, else
// max(stats_conv_location_stride, ceil(spatial_locations / stats_conv_max_locations)).
[[nodiscard]] int statistics_location_stride(const LayerShape& shape, const KfacConfig& config);

// Throws kInvalidArgument unless the shape is consistent (positive sizes, fc has 1 location).
void validate_layer_shape(const LayerShape& shape);

// The method KfacConfig::eigen_max_dim selects for a layer.
[[nodiscard]] InverseMethod select_inverse_method(const LayerShape& shape, const KfacConfig& config);

}  // namespace xacktr::kfac
