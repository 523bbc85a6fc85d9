// The policy/value network on Eigen: forward for a batch (inference and training), backward to
// parameter gradients, the K-FAC captures, and Baselines initialisation.
//
// Data layout (docs/nn.md has the full picture):
// - Input: a batch of N observations, uint8, sample-major, each C x H x W planar (the stacked
//   frames, plane after plane), scaled by 1/255 inside the network.
// - Outputs: logits, a column-major num_actions x N matrix (sample n's logits contiguous);
//   values, N contiguous.
// - Parameters: one flat buffer (see layout.h); layer l is the column-major out x (in+1) matrix
//   [W | b]. Gradients: a flat buffer of the same layout.
//
// K-FAC contract, per layer l, after forward() in training mode (inputs) and after backward()
// (output gradients), valid until the next forward()/backward() on that workspace:
// - layer_inputs(l):  row-major (N*locations) x (in+1), last column the constant 1 (the A side);
//                     policy and value return the same matrix (both read the fc output).
// - output_grads(l):  row-major (N*locations) x out, the gradient of the backward pass's objective
//                     w.r.t. the layer's pre-activation outputs (the G side).
// - the weight gradient: grad_view(grads, l), column-major out x (in+1), bias last column,
//   so that grad_view(grads, l) == output_grads(l)^T * layer_inputs(l) (summed over locations).
// All are Eigen::Map views onto the workspace: zero copy.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "xacktr/core/rng.h"
#include "xacktr/nn/layout.h"

namespace xacktr::nn {

template <typename Scalar>
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;  // column-major
template <typename Scalar>
using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename Scalar>
using MatrixMap = Eigen::Map<Matrix<Scalar>>;
template <typename Scalar>
using ConstMatrixMap = Eigen::Map<const Matrix<Scalar>>;
template <typename Scalar>
using ConstRowMatrixMap = Eigen::Map<const RowMatrix<Scalar>>;

enum class WorkspaceMode {
  kInference,  // forward only; no backward buffers are allocated
  kTraining,   // forward keeps what backward and K-FAC need; backward allowed
};

template <typename Scalar>
class BasicNetwork;

// Activations, patch matrices and gradient buffers for batches of up to max_batch samples,
// allocated once. One per thread (and per concurrently live batch: the learner uses one for the
// rollout batch and one for the expert minibatch). Per-thread scratch is sized for the OpenMP team
// size of the constructing thread; later calls use at most that many threads.
template <typename Scalar>
class BasicWorkspace {
 public:
  // chunk_floats: patch floats lowered per chunk (0 = default 2^18, a cache-sized 1 MiB); the
  // results do not depend on it beyond float rounding. Exposed for tests and tuning.
  BasicWorkspace(const NetworkLayout& layout, int max_batch, WorkspaceMode mode, std::ptrdiff_t chunk_floats = 0);

  [[nodiscard]] int max_batch() const noexcept { return max_batch_; }
  [[nodiscard]] WorkspaceMode mode() const noexcept { return mode_; }
  // Samples in the last forward() (0 before the first).
  [[nodiscard]] int batch() const noexcept { return batch_; }

  // Outputs of the last forward(): num_actions x batch() and batch() values.
  [[nodiscard]] ConstMatrixMap<Scalar> logits() const;
  [[nodiscard]] std::span<const Scalar> values() const;

  // K-FAC captures (see the header comment). layer_inputs needs kTraining; output_grads needs a
  // backward() since the last forward().
  [[nodiscard]] ConstRowMatrixMap<Scalar> layer_inputs(std::size_t l) const;
  [[nodiscard]] ConstRowMatrixMap<Scalar> output_grads(std::size_t l) const;

  // Makes this workspace hold the forward results of examples[0..count) of `from`'s last
  // forward(), in that order, as if forward() had run on those examples' observations with the
  // same parameters: batch() becomes count, example i of this workspace is example examples[i]
  // of `from`. Copies each example's columns of every forward buffer: logits, values, the conv
  // outputs (ReLU masks of backward), the fc input and output, and in kTraining the patch
  // matrices (the conv A sides and weight-gradient inputs). A following backward() (with or
  // without parameter gradients), layer_inputs() and output_grads() then behave as after that
  // forward; output_grads() needs a new backward(). Values equal the subset forward's up to
  // float rounding (the GEMMs of a batch of another size may block differently). `from` is not
  // changed; its backward buffers are not read. Meant for the learner's statistics subset: the
  // rollout forward is not run a second time.
  // Preconditions, each Error(kInvalidArgument) naming the problem, this workspace unchanged:
  // `from` is another workspace (not *this) of the same architecture, `from.batch()` >= 1 (it ran
  // forward()), every index < from.batch() (repeats allowed), 1 <= count <= max_batch(), and
  // `from` is kTraining if this one is (an inference workspace keeps no patches).
  // Cost: one memcpy per example and buffer, about (sum over convs of (K+1+filters)*locations +
  // F + U + A + 3) scalars per example (~790 KB for the paper's float network), no allocation.
  // Threading: like forward(), one call at a time on this workspace, on the calling thread; `from`
  // may be read concurrently by other readers but not written.
  void gather_examples(const BasicWorkspace& from, std::span<const std::uint32_t> examples);

 private:
  friend class BasicNetwork<Scalar>;
  using Buffer = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  const NetworkLayout* layout_;
  int max_batch_;
  WorkspaceMode mode_;
  int batch_ = 0;
  bool have_grads_ = false;
  std::vector<Buffer> patches_;   // per conv: (K+1) x (max_batch*L), last row 1
  std::vector<Buffer> conv_out_;  // per conv: filters x (max_batch*L), post-ReLU
  Buffer fc_in_;                  // (F+1) x max_batch, last row 1
  Buffer fc_out_;                 // (U+1) x max_batch: post-ReLU fc output, last row 1
  Buffer logits_;                 // A x max_batch
  Buffer values_;                 // max_batch
  // kTraining only: gradients w.r.t. pre-activations (the G side) and a col2im scratch.
  std::vector<Buffer> conv_grad_;  // per conv: filters x (max_batch*L)
  Buffer fc_grad_;                 // U x max_batch
  Buffer policy_grad_;             // A x max_batch
  Buffer value_grad_;              // max_batch
  // Per-thread scratch for chunked lowering: inference patches and backward patch gradients of
  // chunk_samples_[l] samples at a time, sized to stay in cache; in backward also the transposed
  // weight gradient of one layer (any but fc) per part.
  std::vector<Buffer> scratch_;
  std::vector<int> chunk_samples_;  // per conv layer
  // kTraining only: per-thread partial weight gradients (threads > 0) of the largest layer.
  std::vector<Buffer> grad_scratch_;
};

struct BackwardOptions {
  // false: only the output gradients (G side) are computed, e.g. for the sampled-Fisher pass;
  // `grads` is then not touched (may be empty) and the weight-gradient GEMMs are skipped.
  bool param_grads = true;
  // true: grads += this pass's gradient (e.g. the expert term after the A2C term).
  bool accumulate = false;
};

// Threading: forward() and backward() are const and may run concurrently from several threads
// as long as each call uses its own workspace and no thread modifies the parameters meanwhile.
// init(), set_params(), mutable params()/layer_params() and set_threads() need exclusive access.
// The intended use: the inference thread and the learner thread each own a Network (or share one
// immutable parameter set); the learner publishes new parameters as one span the inference
// thread copies with set_params() between its forwards.
template <typename Scalar>
class BasicNetwork {
 public:
  // Parameters start at zero: call init() or set_params(). Error(kInvalidArgument) if the
  // architecture is not buildable.
  explicit BasicNetwork(const Architecture& arch);

  [[nodiscard]] const Architecture& architecture() const noexcept { return layout_.architecture(); }
  [[nodiscard]] const NetworkLayout& layout() const noexcept { return layout_; }

  // OpenAI Baselines initialisation: orthogonal weights with gain sqrt(2) for conv and fc, 0.01
  // for the policy head, 1.0 for the value head; zero biases. Layers draw from `rng` in order.
  void init(Rng& rng);

  [[nodiscard]] std::span<Scalar> params() noexcept {
    return {params_.data(), static_cast<std::size_t>(params_.size())};
  }
  [[nodiscard]] std::span<const Scalar> params() const noexcept {
    return {params_.data(), static_cast<std::size_t>(params_.size())};
  }
  // One copy of a whole parameter set; Error(kInvalidArgument) on a size mismatch.
  void set_params(std::span<const Scalar> params);

  // out x (in+1) view of layer l in this network's parameters, or in any flat buffer of the same
  // layout (gradients, optimizer state). Error(kInvalidArgument) if the buffer size differs.
  [[nodiscard]] MatrixMap<Scalar> layer_params(std::size_t l);
  [[nodiscard]] ConstMatrixMap<Scalar> layer_params(std::size_t l) const;
  [[nodiscard]] MatrixMap<Scalar> view(std::span<Scalar> flat, std::size_t l) const;
  [[nodiscard]] ConstMatrixMap<Scalar> view(std::span<const Scalar> flat, std::size_t l) const;

  // OpenMP team size used by this network's calls (0 = the OpenMP default). Applies to the
  // calling thread only; without OpenMP everything runs on the calling thread.
  void set_threads(int threads) noexcept { threads_ = threads; }
  [[nodiscard]] int threads() const noexcept { return threads_; }

  // Forward pass for `batch` samples (obs.size() == batch * layout().input_size()), written as
  // samples first..first+batch-1 of the workspace (first + batch <= ws.max_batch()); ws.batch()
  // becomes first + batch. Results in ws.logits()/ws.values(). Samples before `first` keep what
  // earlier calls wrote: forwards of consecutive parts (first = 0, k, 2k, ...) leave the workspace
  // as one forward of the whole would, and each part's results are bit for bit those of a
  // forward of that part alone (first = 0) with the same thread count. One forward of the whole
  // batch equals them up to float rounding (its GEMMs are of another size). Error(kInvalidArgument)
  // on a size mismatch, a range outside the workspace or a workspace of another layout.
  void forward(BasicWorkspace<Scalar>& ws, std::span<const std::uint8_t> obs, int batch, int first = 0) const;

  // Backward pass of the objective whose gradient w.r.t. the outputs of the last forward() on ws
  // is d_logits (num_actions x batch, column-major) and d_values (batch; empty = zero). Any
  // caller-supplied gradient is fine: the loss gradient (losses.h) or sampled-Fisher targets.
  // May be called several times after one forward (activations are kept). Writes (or adds to)
  // `grads` (flat, params().size()) unless options.param_grads is false. Needs kTraining.
  void backward(BasicWorkspace<Scalar>& ws, std::span<const Scalar> d_logits, std::span<const Scalar> d_values,
                std::span<Scalar> grads, BackwardOptions options = {}) const;

 private:
  NetworkLayout layout_;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> params_;
  int threads_ = 0;
};

using Network = BasicNetwork<float>;
using Workspace = BasicWorkspace<float>;

// gain * (a matrix with orthonormal rows if rows <= cols, else orthonormal columns), from the QR
// decomposition of a Gaussian matrix (drawn column-major from rng), signs corrected so that the
// distribution is uniform (Haar). Computed in double.
[[nodiscard]] Eigen::MatrixXd orthogonal_matrix(int rows, int cols, double gain, Rng& rng);

}  // namespace xacktr::nn
