#include "onednn_training.h"

#include <cstddef>
#include <optional>

namespace xacktr::bench {

using dnnl::memory;
using Dims = memory::dims;

namespace {

memory::desc any_desc(const Dims& dims) { return {dims, memory::data_type::f32, memory::format_tag::any}; }
memory::desc bias_desc(int n) { return {{n}, memory::data_type::f32, memory::format_tag::a}; }

}  // namespace

OneDnnTrainingNetwork::OneDnnTrainingNetwork(const dnnl::engine& engine, int batch, int actions, Rng& rng)
    : engine_(engine) {
  memory::desc src = any_desc({batch, 4, 84, 84});
  src = add_conv(src, 32, 8, 4, rng);
  src = add_conv(src, 64, 4, 2, rng);
  src = add_conv(src, 64, 3, 1, rng);
  src = add_inner_product(src, 512, true, rng);
  add_inner_product(src, actions + 1, false, rng);
  randomize(layers_.back().diff_dst, rng, 0.01F);  // the heads' output gradient: stands in for the loss's
}

void OneDnnTrainingNetwork::randomize(const memory& m, Rng& rng, float scale) {
  auto* data = static_cast<float*>(m.get_data_handle());
  const std::size_t n = m.get_desc().get_size() / sizeof(float);
  for (std::size_t i = 0; i < n; ++i) data[i] = scale * (rng.uniform_float() - 0.5F);
}

memory OneDnnTrainingNetwork::fill(const memory::desc& desc, Rng& rng, float scale) {
  memory m(desc, engine_);
  randomize(m, rng, scale);
  return m;
}

memory OneDnnTrainingNetwork::in_layout(const memory& from, const memory::desc& desc, std::vector<Step>& steps) {
  if (from.get_desc() == desc) return from;
  memory to(desc, engine_);
  steps.push_back({dnnl::reorder(from, to), {{DNNL_ARG_FROM, from}, {DNNL_ARG_TO, to}}});
  return to;
}

void OneDnnTrainingNetwork::add_relu(Layer& layer, std::vector<Step>& backward) {
  const memory::desc dst = layer.dst.get_desc();
  const dnnl::eltwise_forward::primitive_desc fwd(
      {dnnl::prop_kind::forward_training, dnnl::algorithm::eltwise_relu, dst, 0.0F, 0.0F}, engine_);
  const dnnl::eltwise_backward::primitive_desc bwd({dnnl::algorithm::eltwise_relu, dst, dst, 0.0F, 0.0F}, engine_, fwd);
  layer.out = memory(dst, engine_);
  layer.diff_out = memory(dst, engine_);
  layer.diff_dst = memory(dst, engine_);
  forward_.push_back({dnnl::eltwise_forward(fwd), {{DNNL_ARG_SRC, layer.dst}, {DNNL_ARG_DST, layer.out}}});
  backward.push_back(
      {dnnl::eltwise_backward(bwd),
       {{DNNL_ARG_SRC, layer.dst}, {DNNL_ARG_DIFF_DST, layer.diff_out}, {DNNL_ARG_DIFF_SRC, layer.diff_dst}}});
}

template <typename WeightsPd, typename DataPd>
void OneDnnTrainingNetwork::add_backward(Layer& layer, const WeightsPd& weights_pd, const DataPd* data,
                                         std::vector<Step>& backward) {
  const memory src = in_layout(layer.src, weights_pd.src_desc(), backward);
  const memory diff_dst = in_layout(layer.diff_dst, weights_pd.diff_dst_desc(), backward);
  backward.push_back({dnnl::primitive(weights_pd),
                      {{DNNL_ARG_SRC, src},
                       {DNNL_ARG_DIFF_DST, diff_dst},
                       {DNNL_ARG_DIFF_WEIGHTS, memory(weights_pd.diff_weights_desc(), engine_)},
                       {DNNL_ARG_DIFF_BIAS, memory(weights_pd.diff_bias_desc(), engine_)}}});
  if (data == nullptr) return;
  const memory weights = in_layout(layer.weights, data->weights_desc(), backward);
  const memory diff_dst_d = in_layout(layer.diff_dst, data->diff_dst_desc(), backward);
  const memory below = layers_.back().diff_out;  // the layer below's output gradient
  const bool same = data->diff_src_desc() == below.get_desc();
  const memory diff_src = same ? below : memory(data->diff_src_desc(), engine_);
  backward.push_back({dnnl::primitive(*data),
                      {{DNNL_ARG_DIFF_DST, diff_dst_d}, {DNNL_ARG_WEIGHTS, weights}, {DNNL_ARG_DIFF_SRC, diff_src}}});
  if (!same) backward.push_back({dnnl::reorder(diff_src, below), {{DNNL_ARG_FROM, diff_src}, {DNNL_ARG_TO, below}}});
}

template <typename ForwardPd, typename WeightsPd, typename DataPd>
void OneDnnTrainingNetwork::add_layer(const ForwardPd& fwd, const WeightsPd& weights_pd, const DataPd* data, bool relu,
                                      Rng& rng) {
  Layer l;
  l.src = layers_.empty() ? fill(fwd.src_desc(), rng, 1.0F) : layers_.back().out;
  l.weights = fill(fwd.weights_desc(), rng, 0.05F);
  l.dst = memory(fwd.dst_desc(), engine_);
  forward_.push_back({dnnl::primitive(fwd),
                      {{DNNL_ARG_SRC, l.src},
                       {DNNL_ARG_WEIGHTS, l.weights},
                       {DNNL_ARG_BIAS, fill(fwd.bias_desc(), rng, 0.01F)},
                       {DNNL_ARG_DST, l.dst}}});
  std::vector<Step> backward;
  if (relu) {
    add_relu(l, backward);
  } else {
    l.out = l.dst;
    l.diff_dst = memory(fwd.dst_desc(), engine_);
    l.diff_out = l.diff_dst;
  }
  add_backward(l, weights_pd, data, backward);
  layers_.push_back(l);
  backward_.push_back(std::move(backward));
}

memory::desc OneDnnTrainingNetwork::add_conv(const memory::desc& src, int filters, int kernel, int stride, Rng& rng) {
  const Dims in = src.dims();
  const int out_hw = static_cast<int>((in[2] - kernel) / stride + 1);
  const Dims wdims{filters, in[1], kernel, kernel};
  const Dims dst_dims{in[0], filters, out_hw, out_hw};
  const Dims strides{stride, stride};
  const Dims pad{0, 0};
  const auto algo = dnnl::algorithm::convolution_direct;
  const dnnl::convolution_forward::primitive_desc fwd({dnnl::prop_kind::forward_training, algo, src, any_desc(wdims),
                                                       bias_desc(filters), any_desc(dst_dims), strides, pad, pad},
                                                      engine_);
  const dnnl::convolution_backward_weights::primitive_desc bw(
      {algo, any_desc(in), any_desc(wdims), bias_desc(filters), any_desc(dst_dims), strides, pad, pad}, engine_, fwd);
  std::optional<dnnl::convolution_backward_data::primitive_desc> bd;
  if (!layers_.empty()) {  // the first layer's input gradient is never needed
    bd.emplace(dnnl::convolution_backward_data::desc(algo, any_desc(in), any_desc(wdims), any_desc(dst_dims), strides,
                                                     pad, pad),
               engine_, fwd);
  }
  add_layer(fwd, bw, bd ? &*bd : nullptr, true, rng);
  return fwd.dst_desc();
}

memory::desc OneDnnTrainingNetwork::add_inner_product(const memory::desc& src, int outputs, bool relu, Rng& rng) {
  Dims wdims = src.dims();
  wdims[0] = outputs;
  const Dims dst_dims{src.dims()[0], outputs};
  const dnnl::inner_product_forward::primitive_desc fwd(
      {dnnl::prop_kind::forward_training, src, any_desc(wdims), bias_desc(outputs), any_desc(dst_dims)}, engine_);
  const dnnl::inner_product_backward_weights::primitive_desc bw(
      {any_desc(src.dims()), any_desc(wdims), bias_desc(outputs), any_desc(dst_dims)}, engine_, fwd);
  const dnnl::inner_product_backward_data::primitive_desc bd(
      {any_desc(src.dims()), any_desc(wdims), any_desc(dst_dims)}, engine_, fwd);
  add_layer(fwd, bw, &bd, relu, rng);
  return fwd.dst_desc();
}

void OneDnnTrainingNetwork::forward_backward(dnnl::stream& stream) {
  for (Step& s : forward_) s.primitive.execute(stream, s.args);
  for (auto layer = backward_.rbegin(); layer != backward_.rend(); ++layer) {
    for (Step& s : *layer) s.primitive.execute(stream, s.args);
  }
  stream.wait();
}

}  // namespace xacktr::bench
