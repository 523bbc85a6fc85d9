#include "xacktr/nn/network.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "parallel.h"
#include "team_work.h"
#include "xacktr/core/error.h"

namespace xacktr::nn {
namespace {

using detail::split_range;
using detail::team_for;
using Eigen::Index;

template <typename Scalar>
using StridedMap = Eigen::Map<Matrix<Scalar>, 0, Eigen::OuterStride<>>;

template <typename Scalar>
void set_ones_row(Scalar* data, Index rows, Index cols) {
  for (Index j = 0; j < cols; ++j) data[j * rows + rows - 1] = 1;
}
template <typename Buffer>
void set_ones_row(Buffer& buffer, Index rows, Index cols) {
  set_ones_row(buffer.data(), rows, cols);
}

// Patch floats per lowering chunk: 1 MiB of float32, so that a chunk's patches are still in cache
// when its GEMM reads them.
constexpr Index kChunkFloats = Index{1} << 18U;
// The sample chunks of a conv layer's lowering for a batch of n: at most max_chunk samples each
// (the workspace's scratch size), sizes within one sample of each other, and, when the layer is
// split across a team, a multiple of the team size of them so that every thread gets the same
// number of samples (a tail chunk left one thread idle while the other finished).
struct Chunks {
  Index n = 0;
  Index count = 1;
  bool parallel = false;
  [[nodiscard]] Index begin(Index c) const { return n * c / count; }
  [[nodiscard]] Index size(Index c) const { return begin(c + 1) - begin(c); }
};

// Whether backward forms layer l's weight gradient as (A G^T)^T in the per-thread scratch
// (detail::weight_gradient): every layer but fc.
bool weight_gradient_via_transpose(const NetworkLayout& layout, std::size_t l) { return l != layout.fc_layer(); }

Chunks chunks_for(Index n, Index max_chunk, int team, double macs) {
  Chunks ch{.n = n, .count = (n + max_chunk - 1) / max_chunk};
  ch.parallel = team > 1 && n > 1 && macs >= detail::kParallelMinMacs;
  if (ch.parallel) ch.count = std::min(n, (ch.count + team - 1) / team * team);
  return ch;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Workspace

template <typename Scalar>
BasicWorkspace<Scalar>::BasicWorkspace(const NetworkLayout& layout, int max_batch, WorkspaceMode mode,
                                       std::ptrdiff_t chunk_floats)
    : layout_(&layout), max_batch_(max_batch), mode_(mode) {
  if (chunk_floats <= 0) chunk_floats = kChunkFloats;
  if (max_batch < 1) throw_invalid_argument("nn workspace: max_batch must be >= 1, not " + std::to_string(max_batch));
  const auto& layers = layout.layers();
  const std::size_t nc = layout.num_convs();
  const Index nb = max_batch;
  const bool training = mode == WorkspaceMode::kTraining;
  Index scratch_size = 0;
  patches_.resize(nc);
  chunk_samples_.resize(nc);
  conv_out_.resize(nc);
  if (training) conv_grad_.resize(nc);
  for (std::size_t i = 0; i < nc; ++i) {
    const LayerInfo& l = layers[i];
    const Index cols = nb * l.locations;
    const Index per_sample = static_cast<Index>(l.in_dim + 1) * l.locations;
    chunk_samples_[i] = static_cast<int>(std::clamp<Index>(chunk_floats / per_sample, 1, nb));
    scratch_size = std::max(scratch_size, per_sample * chunk_samples_[i]);
    if (training) {
      patches_[i].setZero(static_cast<Index>(l.in_dim + 1) * cols);
      set_ones_row(patches_[i], l.in_dim + 1, cols);
      conv_grad_[i].setZero(static_cast<Index>(l.out_dim) * cols);
    }
    conv_out_[i].setZero(static_cast<Index>(l.out_dim) * cols);
  }
  if (training) {  // backward's transposed weight gradients use the scratch too
    for (std::size_t l = 0; l < layers.size(); ++l) {
      if (weight_gradient_via_transpose(layout, l)) {
        scratch_size = std::max(scratch_size, static_cast<Index>(layers[l].param_count()));
      }
    }
  }
  scratch_.resize(static_cast<std::size_t>(std::max(1, detail::max_threads())));
  for (Buffer& b : scratch_) b.setZero(scratch_size);
  if (training) {
    std::size_t largest = 0;
    for (const LayerInfo& l : layers) largest = std::max(largest, l.param_count());
    grad_scratch_.resize(scratch_.size() - 1);
    for (Buffer& b : grad_scratch_) b.setZero(static_cast<Index>(largest));
  }
  const LayerInfo& fc = layers[layout.fc_layer()];
  fc_in_.setZero(static_cast<Index>(fc.in_dim + 1) * nb);
  set_ones_row(fc_in_, fc.in_dim + 1, nb);
  fc_out_.setZero(static_cast<Index>(fc.out_dim + 1) * nb);
  set_ones_row(fc_out_, fc.out_dim + 1, nb);
  logits_.setZero(static_cast<Index>(layout.num_actions()) * nb);
  values_.setZero(nb);
  if (training) {
    fc_grad_.setZero(static_cast<Index>(fc.out_dim) * nb);
    policy_grad_.setZero(static_cast<Index>(layout.num_actions()) * nb);
    value_grad_.setZero(nb);
  }
}

template <typename Scalar>
ConstMatrixMap<Scalar> BasicWorkspace<Scalar>::logits() const {
  return {logits_.data(), layout_->num_actions(), batch_};
}

template <typename Scalar>
std::span<const Scalar> BasicWorkspace<Scalar>::values() const {
  return {values_.data(), static_cast<std::size_t>(batch_)};
}

template <typename Scalar>
ConstRowMatrixMap<Scalar> BasicWorkspace<Scalar>::layer_inputs(std::size_t l) const {
  if (mode_ != WorkspaceMode::kTraining)
    throw_invalid_argument("nn workspace: layer_inputs needs a training workspace");
  const LayerInfo& info = layout_->layer(l);
  const Index rows = static_cast<Index>(batch_) * info.locations;
  const Scalar* data = nullptr;
  if (l < layout_->num_convs()) {
    data = patches_[l].data();
  } else if (l == layout_->fc_layer()) {
    data = fc_in_.data();
  } else {
    data = fc_out_.data();
  }
  return {data, rows, info.in_dim + 1};
}

template <typename Scalar>
ConstRowMatrixMap<Scalar> BasicWorkspace<Scalar>::output_grads(std::size_t l) const {
  if (mode_ != WorkspaceMode::kTraining || !have_grads_) {
    throw_invalid_argument("nn workspace: output_grads needs a backward() after the last forward()");
  }
  const LayerInfo& info = layout_->layer(l);
  const Index rows = static_cast<Index>(batch_) * info.locations;
  const Scalar* data = nullptr;
  if (l < layout_->num_convs()) {
    data = conv_grad_[l].data();
  } else if (l == layout_->fc_layer()) {
    data = fc_grad_.data();
  } else if (l == layout_->policy_layer()) {
    data = policy_grad_.data();
  } else {
    data = value_grad_.data();
  }
  return {data, rows, info.out_dim};
}

template <typename Scalar>
void BasicWorkspace<Scalar>::gather_examples(const BasicWorkspace& from, std::span<const std::uint32_t> examples) {
  if (&from == this) throw_invalid_argument("nn workspace: gather_examples from the workspace itself");
  if (from.layout_->architecture() != layout_->architecture()) {
    throw_invalid_argument("nn workspace: gather_examples from a workspace made for another architecture");
  }
  const bool training = mode_ == WorkspaceMode::kTraining;
  if (training && from.mode_ != WorkspaceMode::kTraining) {
    throw_invalid_argument("nn workspace: gather_examples into a training workspace needs a training source");
  }
  if (from.batch_ == 0) throw_invalid_argument("nn workspace: gather_examples from a workspace before any forward");
  if (examples.empty() || examples.size() > static_cast<std::size_t>(max_batch_)) {
    throw_invalid_argument("nn workspace: gather_examples of " + std::to_string(examples.size()) +
                           " examples outside 1.." + std::to_string(max_batch_));
  }
  for (std::size_t i = 0; i < examples.size(); ++i) {
    if (examples[i] >= static_cast<std::uint32_t>(from.batch_)) {
      throw_invalid_argument("nn workspace: gather_examples index " + std::to_string(examples[i]) + " (entry " +
                             std::to_string(i) + ") outside the source batch 0.." + std::to_string(from.batch_ - 1));
    }
  }
  // Every buffer is example-major: example n owns `width` contiguous scalars at n * width.
  const auto gather = [&](const Buffer& src, Buffer& dst, Index width) {
    const auto bytes = static_cast<std::size_t>(width) * sizeof(Scalar);
    for (std::size_t i = 0; i < examples.size(); ++i) {
      std::memcpy(dst.data() + static_cast<Index>(i) * width, src.data() + static_cast<Index>(examples[i]) * width,
                  bytes);
    }
  };
  const auto& layers = layout_->layers();
  for (std::size_t c = 0; c < layout_->num_convs(); ++c) {
    const LayerInfo& l = layers[c];
    if (training) gather(from.patches_[c], patches_[c], static_cast<Index>(l.in_dim + 1) * l.locations);
    gather(from.conv_out_[c], conv_out_[c], static_cast<Index>(l.out_dim) * l.locations);
  }
  const LayerInfo& fc = layers[layout_->fc_layer()];
  gather(from.fc_in_, fc_in_, fc.in_dim + 1);
  gather(from.fc_out_, fc_out_, fc.out_dim + 1);
  gather(from.logits_, logits_, layout_->num_actions());
  gather(from.values_, values_, 1);
  batch_ = static_cast<int>(examples.size());
  have_grads_ = false;
}

// ---------------------------------------------------------------------------------------------
// Network

template <typename Scalar>
BasicNetwork<Scalar>::BasicNetwork(const Architecture& arch) : layout_(arch) {
  params_.setZero(static_cast<Index>(layout_.param_count()));
}

template <typename Scalar>
void BasicNetwork<Scalar>::init(Rng& rng) {
  for (std::size_t l = 0; l < layout_.num_layers(); ++l) {
    const LayerInfo& info = layout_.layer(l);
    double gain = std::sqrt(2.0);
    if (l == layout_.policy_layer()) gain = 0.01;
    if (l == layout_.value_layer()) gain = 1.0;
    const Eigen::MatrixXd w = orthogonal_matrix(info.out_dim, info.in_dim, gain, rng);
    auto block = layer_params(l);
    block.leftCols(info.in_dim) = w.cast<Scalar>();
    block.col(info.in_dim).setZero();
  }
}

template <typename Scalar>
void BasicNetwork<Scalar>::set_params(std::span<const Scalar> params) {
  if (params.size() != layout_.param_count()) {
    throw_invalid_argument("nn: set_params got " + std::to_string(params.size()) + " values, the network has " +
                           std::to_string(layout_.param_count()));
  }
  std::memcpy(params_.data(), params.data(), params.size_bytes());
}

template <typename Scalar>
MatrixMap<Scalar> BasicNetwork<Scalar>::layer_params(std::size_t l) {
  return view(params(), l);
}

template <typename Scalar>
ConstMatrixMap<Scalar> BasicNetwork<Scalar>::layer_params(std::size_t l) const {
  return view(params(), l);
}

template <typename Scalar>
MatrixMap<Scalar> BasicNetwork<Scalar>::view(std::span<Scalar> flat, std::size_t l) const {
  if (flat.size() != layout_.param_count()) {
    throw_invalid_argument("nn: a parameter-layout buffer must have " + std::to_string(layout_.param_count()) +
                           " values, not " + std::to_string(flat.size()));
  }
  const LayerInfo& info = layout_.layer(l);
  return {flat.data() + info.param_offset, info.out_dim, info.in_dim + 1};
}

template <typename Scalar>
ConstMatrixMap<Scalar> BasicNetwork<Scalar>::view(std::span<const Scalar> flat, std::size_t l) const {
  if (flat.size() != layout_.param_count()) {
    throw_invalid_argument("nn: a parameter-layout buffer must have " + std::to_string(layout_.param_count()) +
                           " values, not " + std::to_string(flat.size()));
  }
  const LayerInfo& info = layout_.layer(l);
  return {flat.data() + info.param_offset, info.out_dim, info.in_dim + 1};
}

template <typename Scalar>
void BasicNetwork<Scalar>::forward(BasicWorkspace<Scalar>& ws, std::span<const std::uint8_t> obs, int batch,
                                   int first) const {
  if (ws.layout_->architecture() != layout_.architecture()) {
    throw_invalid_argument("nn: forward with a workspace made for another architecture");
  }
  if (first < 0 || batch < 1 || batch > ws.max_batch_ - first) {
    throw_invalid_argument("nn: forward of samples " + std::to_string(first) + ".." +
                           std::to_string(static_cast<long long>(first) + batch - 1) + " outside 0.." +
                           std::to_string(ws.max_batch_ - 1) + " (batch " + std::to_string(batch) + ")");
  }
  if (obs.size() != static_cast<std::size_t>(batch) * layout_.input_size()) {
    throw_invalid_argument("nn: forward got " + std::to_string(obs.size()) + " input bytes, expected " +
                           std::to_string(static_cast<std::size_t>(batch) * layout_.input_size()));
  }
  const int team_size =
      std::clamp(threads_ > 0 ? threads_ : detail::max_threads(), 1, static_cast<int>(ws.scratch_.size()));
  const detail::TeamSizeScope team_scope(team_size);  // the lowering loops' teams too
  const auto& layers = layout_.layers();
  const std::size_t nc = layout_.num_convs();
  const Index n = batch;
  const bool training = ws.mode_ == WorkspaceMode::kTraining;
  for (std::size_t i = 0; i < nc; ++i) {
    const LayerInfo& info = layers[i];
    const Index rows = info.in_dim + 1;
    const Index loc = info.locations;
    const auto weights = layer_params(i);
    const std::uint8_t* obs_in = obs.data();
    const Index in_per_sample = info.conv.in_size();
    const Scalar* act_in = i > 0 ? ws.conv_out_[i - 1].data() + first * in_per_sample : nullptr;
    const int team = team_size;
    const Chunks ch = chunks_for(n, ws.chunk_samples_[i], team, info.macs_per_sample() * static_cast<double>(n));
    const Index chunks = ch.count;
    [[maybe_unused]] const bool parallel_worthwhile = ch.parallel;
    // Lower and multiply chunk by chunk while the chunk's patches are in cache. Training keeps all
    // patches (the K-FAC A side and the weight-gradient input); inference reuses per-thread scratch.
    XACKTR_NN_PARALLEL_CHUNKS
    for (Index c = 0; c < chunks; ++c) {
      const Index s0 = ch.begin(c);
      const Index ns = ch.size(c);
      Scalar* patches = training ? ws.patches_[i].data() + (first + s0) * loc * rows
                                 : ws.scratch_[static_cast<std::size_t>(detail::thread_index())].data();
      if (i == 0) {
        im2col_planar_u8<Scalar>(info.conv, obs_in + s0 * in_per_sample, static_cast<int>(ns), Scalar{1} / Scalar{255},
                                 patches);
      } else {
        im2col_interleaved<Scalar>(info.conv, act_in + s0 * in_per_sample, static_cast<int>(ns), patches);
      }
      if (!training) set_ones_row(patches, rows, ns * loc);
      MatrixMap<Scalar> out(ws.conv_out_[i].data() + (first + s0) * loc * info.out_dim, info.out_dim, ns * loc);
      out.noalias() = weights * ConstMatrixMap<Scalar>(patches, rows, ns * loc);
      relu_inplace(out.data(), static_cast<std::size_t>(out.size()));
    }
  }
  const LayerInfo& fc = layers[layout_.fc_layer()];
  MatrixMap<Scalar> fc_in(ws.fc_in_.data() + first * (fc.in_dim + 1), fc.in_dim + 1, n);
  fc_in.topRows(fc.in_dim) = ConstMatrixMap<Scalar>(ws.conv_out_[nc - 1].data() + first * fc.in_dim, fc.in_dim, n);
  StridedMap<Scalar> hidden(ws.fc_out_.data() + first * (fc.out_dim + 1), fc.out_dim, n,
                            Eigen::OuterStride<>(fc.out_dim + 1));
  const auto fc_weights = layer_params(layout_.fc_layer());
  // Split by output units: with small batches a column split would leave each thread a GEMM only
  // a few samples wide.
  split_range(team_for(team_size, fc.macs_per_sample() * static_cast<double>(n)), fc.out_dim,
              [&](Index b, Index c, int) { hidden.middleRows(b, c).noalias() = fc_weights.middleRows(b, c) * fc_in; });
  hidden = hidden.cwiseMax(Scalar{0});
  ConstMatrixMap<Scalar> head_in(ws.fc_out_.data() + first * (fc.out_dim + 1), fc.out_dim + 1, n);
  MatrixMap<Scalar>(ws.logits_.data() + first * layout_.num_actions(), layout_.num_actions(), n).noalias() =
      layer_params(layout_.policy_layer()) * head_in;
  MatrixMap<Scalar>(ws.values_.data() + first, 1, n).noalias() = layer_params(layout_.value_layer()) * head_in;
  ws.batch_ = first + batch;
  ws.have_grads_ = false;
}

template <typename Scalar>
void BasicNetwork<Scalar>::backward(BasicWorkspace<Scalar>& ws, std::span<const Scalar> d_logits,
                                    std::span<const Scalar> d_values, std::span<Scalar> grads,
                                    BackwardOptions options) const {
  if (ws.layout_->architecture() != layout_.architecture()) {
    throw_invalid_argument("nn: backward with a workspace made for another architecture");
  }
  if (ws.mode_ != WorkspaceMode::kTraining) throw_invalid_argument("nn: backward needs a training workspace");
  if (ws.batch_ == 0) throw_invalid_argument("nn: backward before any forward");
  const Index n = ws.batch_;
  const Index actions = layout_.num_actions();
  if (d_logits.size() != static_cast<std::size_t>(actions * n)) {
    throw_invalid_argument("nn: backward got " + std::to_string(d_logits.size()) + " logit gradients, expected " +
                           std::to_string(actions * n));
  }
  if (!d_values.empty() && d_values.size() != static_cast<std::size_t>(n)) {
    throw_invalid_argument("nn: backward got " + std::to_string(d_values.size()) + " value gradients, expected " +
                           std::to_string(n) + " (or none)");
  }
  if (options.param_grads && grads.size() != layout_.param_count()) {
    throw_invalid_argument("nn: backward gradient buffer has " + std::to_string(grads.size()) + " values, expected " +
                           std::to_string(layout_.param_count()));
  }
  const int team_size =
      std::clamp(threads_ > 0 ? threads_ : detail::max_threads(), 1, static_cast<int>(ws.scratch_.size()));
  const detail::TeamSizeScope team_scope(team_size);  // the lowering loops' teams too
  const bool acc = options.accumulate;
  const auto& layers = layout_.layers();
  const std::size_t nc = layout_.num_convs();
  const LayerInfo& fc = layers[layout_.fc_layer()];
  const Index units = fc.out_dim;

  // Heads.
  MatrixMap<Scalar> g_policy(ws.policy_grad_.data(), actions, n);
  g_policy = ConstMatrixMap<Scalar>(d_logits.data(), actions, n);
  MatrixMap<Scalar> g_value(ws.value_grad_.data(), 1, n);
  if (d_values.empty()) {
    g_value.setZero();
  } else {
    g_value = ConstMatrixMap<Scalar>(d_values.data(), 1, n);
  }
  const auto weight_grad = [&](std::size_t l, const auto& g_out, const auto& inputs) {
    const double macs = layers[l].macs_per_sample() * static_cast<double>(n);
    detail::weight_gradient<Scalar>(view(grads, l), g_out, inputs, weight_gradient_via_transpose(layout_, l),
                                    team_for(team_size, macs), ws.scratch_, ws.grad_scratch_, acc);
  };
  ConstMatrixMap<Scalar> head_in(ws.fc_out_.data(), units + 1, n);
  if (options.param_grads) {
    weight_grad(layout_.policy_layer(), g_policy, head_in);
    weight_grad(layout_.value_layer(), g_value, head_in);
  }

  // fc.
  MatrixMap<Scalar> g_fc(ws.fc_grad_.data(), units, n);
  g_fc.noalias() = layer_params(layout_.policy_layer()).leftCols(units).transpose() * g_policy;
  if (!d_values.empty()) g_fc.noalias() += layer_params(layout_.value_layer()).leftCols(units).transpose() * g_value;
  const StridedMap<Scalar> hidden(ws.fc_out_.data(), units, n, Eigen::OuterStride<>(units + 1));
  g_fc = (hidden.array() > Scalar{0}).select(g_fc, Scalar{0});
  ConstMatrixMap<Scalar> fc_in(ws.fc_in_.data(), fc.in_dim + 1, n);
  if (options.param_grads) weight_grad(layout_.fc_layer(), g_fc, fc_in);

  // Last conv output (its NHWC map is the fc input), then the conv stack top-down.
  MatrixMap<Scalar> g_last(ws.conv_grad_[nc - 1].data(), fc.in_dim, n);
  const auto fc_weights_t = layer_params(layout_.fc_layer()).leftCols(fc.in_dim).transpose();
  split_range(team_for(team_size, fc.macs_per_sample() * static_cast<double>(n)), fc.in_dim,
              [&](Index b, Index c, int) { g_last.middleRows(b, c).noalias() = fc_weights_t.middleRows(b, c) * g_fc; });
  relu_backward_inplace(ws.conv_out_[nc - 1].data(), g_last.data(), static_cast<std::size_t>(g_last.size()));
  for (std::size_t i = nc; i-- > 0;) {
    const LayerInfo& info = layers[i];
    const Index cols = n * info.locations;
    ConstMatrixMap<Scalar> g_out(ws.conv_grad_[i].data(), info.out_dim, cols);
    if (options.param_grads)
      weight_grad(i, g_out, ConstMatrixMap<Scalar>(ws.patches_[i].data(), info.in_dim + 1, cols));
    if (i == 0) break;
    // Patch gradients and their col2im chunk by chunk (in cache, never the whole K x N*L matrix).
    const LayerInfo& below = layers[i - 1];
    const Index loc = info.locations;
    const Index below_per_sample = static_cast<Index>(below.out_dim) * below.locations;
    const auto weights_t = layer_params(i).leftCols(info.in_dim).transpose();
    const int team = team_size;
    const Chunks ch = chunks_for(n, ws.chunk_samples_[i], team, info.macs_per_sample() * static_cast<double>(n));
    const Index chunks = ch.count;
    [[maybe_unused]] const bool parallel_worthwhile = ch.parallel;
    XACKTR_NN_PARALLEL_CHUNKS
    for (Index c = 0; c < chunks; ++c) {
      const Index s0 = ch.begin(c);
      const Index ns = ch.size(c);
      MatrixMap<Scalar> g_patches(ws.scratch_[static_cast<std::size_t>(detail::thread_index())].data(), info.in_dim,
                                  ns * loc);
      g_patches.noalias() = weights_t * g_out.middleCols(s0 * loc, ns * loc);
      Scalar* g_below = ws.conv_grad_[i - 1].data() + s0 * below_per_sample;
      col2im_interleaved<Scalar>(info.conv, g_patches.data(), static_cast<int>(ns), g_below);
      relu_backward_inplace(ws.conv_out_[i - 1].data() + s0 * below_per_sample, g_below,
                            static_cast<std::size_t>(ns * below_per_sample));
    }
  }
  ws.have_grads_ = true;
}

Eigen::MatrixXd orthogonal_matrix(int rows, int cols, double gain, Rng& rng) {
  if (rows < 1 || cols < 1) throw_invalid_argument("nn: orthogonal_matrix needs positive sizes");
  const bool wide = rows <= cols;  // orthonormal rows
  const Index m = wide ? cols : rows;
  const Index k = wide ? rows : cols;
  Eigen::MatrixXd a(m, k);
  for (Index j = 0; j < k; ++j) {
    for (Index i = 0; i < m; ++i) a(i, j) = rng.normal();
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, k);
  for (Index j = 0; j < k; ++j) {
    if (qr.matrixQR()(j, j) < 0) q.col(j) = -q.col(j);
  }
  q *= gain;
  if (wide) return q.transpose();
  return q;
}

template class BasicWorkspace<float>;
template class BasicWorkspace<double>;
template class BasicNetwork<float>;
template class BasicNetwork<double>;

}  // namespace xacktr::nn
