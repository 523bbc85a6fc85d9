// onednn_bench: the paper network's forward pass in xacktr::nn beside the same layers as oneDNN
// primitives (Debian libdnnl-dev, an optional bench-only dependency), fp32 and bf16, at the acting
// batch (32) and the learner's (640), same threads, alternating in one run; then forward +
// backward at 640, fp32 (onednn_training.h: every weight gradient, every data gradient but the
// first layer's, as nn). It answers two of the speed issue's levers: does oneDNN's fp32
// convolution beat im2col + Eigen GEMM clearly, and what would a bf16 forward buy. Nothing in the
// product uses oneDNN.
//
//   onednn_bench [--threads N] [--seconds S] [--actions A]
//
// oneDNN's input is the observation already scaled to float in NCHW (nn converts uint8 inside its
// lowering); the reorder into oneDNN's blocked layout is timed, the scaling is not. Weights are
// random, reordered once into each primitive's preferred layout (not timed). DNNL_VERBOSE=1 prints
// the implementation each primitive runs.
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <oneapi/dnnl/dnnl.hpp>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "bench_timing.h"
#include "onednn_training.h"
#include "xacktr/core/rng.h"
#include "xacktr/nn/build_info.h"
#include "xacktr/nn/network.h"

namespace {

using namespace xacktr;
using dnnl::memory;
using Dims = memory::dims;

struct Options {
  int threads = 2;
  double seconds = 2.0;
  int actions = 18;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--threads" && has_value) {
      o.threads = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seconds" && has_value) {
      o.seconds = std::max(0.1, std::atof(argv[++i]));
    } else if (a == "--actions" && has_value) {
      o.actions = std::max(2, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: onednn_bench [--threads N] [--seconds S] [--actions A]\n");
      std::exit(2);
    }
  }
  return o;
}

// The paper's network as a chain of oneDNN inference primitives for one batch size and data type:
// conv 8x8/4 (32) -> conv 4x4/2 (64) -> conv 3x3/1 (64) -> fc 512, each with a fused ReLU, then
// the policy and value heads as one inner product of actions + 1 outputs.
class OneDnnNetwork {
 public:
  OneDnnNetwork(const dnnl::engine& engine, int batch, memory::data_type type, int actions, Rng& rng)
      : engine_(engine), type_(type), input_({{batch, 4, 84, 84}, memory::data_type::f32, memory::format_tag::nchw}) {
    input_memory_ = memory(input_, engine_);
    fill(input_memory_, rng, 1.0F);
    memory::desc src = memory::desc({batch, 4, 84, 84}, type_, memory::format_tag::any);
    src = add_conv(src, 32, 8, 4, rng, true);
    src = add_conv(src, 64, 4, 2, rng, false);
    src = add_conv(src, 64, 3, 1, rng, false);
    src = add_inner_product(src, 512, true, rng);
    add_inner_product(src, actions + 1, false, rng);
  }

  void forward(dnnl::stream& stream) {
    input_reorder_.execute(stream, input_memory_, first_src_);
    for (std::size_t i = 0; i < layers_.size(); ++i) layers_[i].execute(stream, args_[i]);
    stream.wait();
  }

 private:
  static void fill(const memory& m, Rng& rng, float scale) {
    auto* data = static_cast<float*>(m.get_data_handle());
    const std::size_t n = m.get_desc().get_size() / sizeof(float);
    for (std::size_t i = 0; i < n; ++i) data[i] = scale * (rng.uniform_float() - 0.5F);
  }

  // Random float weights of `dims` (plain layout `tag`) reordered into the primitive's `wanted`.
  memory weights(const Dims& dims, memory::format_tag tag, const memory::desc& wanted, Rng& rng) {
    memory plain({dims, memory::data_type::f32, tag}, engine_);
    fill(plain, rng, 0.05F);
    memory out(wanted, engine_);
    dnnl::stream s(engine_);
    dnnl::reorder(plain, out).execute(s, plain, out);
    s.wait();
    return out;
  }

  static dnnl::primitive_attr relu_attr(bool relu) {
    dnnl::primitive_attr attr;
    if (relu) {
      dnnl::post_ops ops;
      ops.append_eltwise(1.0F, dnnl::algorithm::eltwise_relu, 0.0F, 0.0F);
      attr.set_post_ops(ops);
    }
    return attr;
  }

  memory::desc add_conv(const memory::desc& src, int filters, int kernel, int stride, Rng& rng, bool first) {
    const Dims in = src.dims();
    const int out_hw = static_cast<int>((in[2] - kernel) / stride + 1);
    const Dims wdims{filters, in[1], kernel, kernel};
    const memory::desc wei(wdims, type_, memory::format_tag::any);
    const memory::desc bias({filters}, memory::data_type::f32, memory::format_tag::a);
    const memory::desc dst({in[0], filters, out_hw, out_hw}, type_, memory::format_tag::any);
    const dnnl::convolution_forward::desc op(dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
                                             src, wei, bias, dst, {stride, stride}, {0, 0}, {0, 0});
    const dnnl::convolution_forward::primitive_desc pd(op, relu_attr(true), engine_);
    memory src_memory = first ? memory(pd.src_desc(), engine_) : last_dst_;
    if (first) {
      first_src_ = src_memory;
      input_reorder_ = dnnl::reorder(input_memory_, first_src_);
    }
    push(dnnl::convolution_forward(pd), src_memory, weights(wdims, memory::format_tag::oihw, pd.weights_desc(), rng),
         bias_memory(bias, rng), pd.dst_desc());
    return pd.dst_desc();
  }

  memory::desc add_inner_product(const memory::desc& src, int outputs, bool relu, Rng& rng) {
    Dims wdims = src.dims();
    wdims[0] = outputs;
    const memory::desc wei(wdims, type_, memory::format_tag::any);
    const memory::desc bias({outputs}, memory::data_type::f32, memory::format_tag::a);
    const memory::desc dst({src.dims()[0], outputs}, type_, memory::format_tag::any);
    const dnnl::inner_product_forward::desc op(dnnl::prop_kind::forward_inference, src, wei, bias, dst);
    const dnnl::inner_product_forward::primitive_desc pd(op, relu_attr(relu), engine_);
    const memory::format_tag plain = wdims.size() == 4 ? memory::format_tag::oihw : memory::format_tag::oi;
    push(dnnl::inner_product_forward(pd), last_dst_, weights(wdims, plain, pd.weights_desc(), rng),
         bias_memory(bias, rng), pd.dst_desc());
    return pd.dst_desc();
  }

  memory bias_memory(const memory::desc& desc, Rng& rng) {
    memory m(desc, engine_);
    fill(m, rng, 0.01F);
    return m;
  }

  void push(dnnl::primitive prim, const memory& src, const memory& wei, const memory& bias,
            const memory::desc& dst_desc) {
    last_dst_ = memory(dst_desc, engine_);
    layers_.push_back(std::move(prim));
    args_.push_back({{DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, wei}, {DNNL_ARG_BIAS, bias}, {DNNL_ARG_DST, last_dst_}});
  }

  dnnl::engine engine_;
  memory::data_type type_;
  memory::desc input_;
  memory input_memory_;
  memory first_src_;
  dnnl::reorder input_reorder_;
  memory last_dst_;
  std::vector<dnnl::primitive> layers_;
  std::vector<std::unordered_map<int, memory>> args_;
};

// Forward + backward at the learner's batch: nn (training workspace, fixed output gradients)
// against OneDnnTrainingNetwork, alternating.
void train_at_640(const Options& opt, const dnnl::engine& engine, dnnl::stream& stream, const nn::Network& net,
                  const std::vector<std::uint8_t>& obs, Rng& rng, int rounds) {
  constexpr int kBatch = 640;
  const nn::NetworkLayout& layout = net.layout();
  nn::Workspace ws(layout, kBatch, nn::WorkspaceMode::kTraining);
  std::vector<float> grads(net.params().size());
  std::vector<float> d_logits(static_cast<std::size_t>(opt.actions) * kBatch), d_values(kBatch);
  for (float& d : d_logits) d = 0.01F * (rng.uniform_float() - 0.5F);
  for (float& d : d_values) d = 0.01F * (rng.uniform_float() - 0.5F);
  bench::OneDnnTrainingNetwork dnn(engine, kBatch, opt.actions, rng);
  const auto ours = [&] {
    net.forward(ws, obs, kBatch);
    net.backward(ws, d_logits, d_values, grads);
  };
  const auto theirs = [&] { dnn.forward_backward(stream); };
  const double slice = opt.seconds / rounds / 2;
  std::vector<double> r_ours, r_dnn, q;
  for (int round = 0; round < rounds; ++round) {
    r_ours.push_back(kBatch / bench::seconds_per_call(ours, slice));
    r_dnn.push_back(kBatch / bench::seconds_per_call(theirs, slice));
    q.push_back(r_dnn.back() / r_ours.back());
  }
  std::printf("%-12s %14.0f %14.0f %14s %11.2fx\n", "640 fwd+bwd", bench::median(r_ours), bench::median(r_dnn), "-",
              bench::median(q));
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
  omp_set_num_threads(opt.threads);  // oneDNN's OpenMP runtime takes its team from here
  dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  dnnl::stream stream(engine);
  Rng rng(1);

  nn::Network net(nn::Architecture::paper(opt.actions));
  net.init(rng);
  net.set_threads(opt.threads);
  const nn::NetworkLayout& layout = net.layout();
  std::vector<std::uint8_t> obs(layout.input_size() * 640);
  for (auto& x : obs) x = static_cast<std::uint8_t>(rng.uniform_below(256));

  std::printf("onednn_bench: paper network forward, %d thread(s), oneDNN %d.%d.%d, nn kernels %s (%s)\n", opt.threads,
              dnnl::version()->major, dnnl::version()->minor, dnnl::version()->patch,
              nn::isa_level().empty() ? "one ISA" : nn::isa_level().c_str(), nn::simd_instruction_sets().c_str());
  std::printf("%-12s %14s %14s %14s %12s %12s\n", "batch", "xacktr nn /s", "oneDNN f32 /s", "oneDNN bf16 /s",
              "f32 / nn", "bf16 / nn");
  constexpr int kRounds = 5;
  for (const int batch : {32, 640}) {
    nn::Workspace ws(layout, batch, nn::WorkspaceMode::kInference);
    OneDnnNetwork f32(engine, batch, memory::data_type::f32, opt.actions, rng);
    OneDnnNetwork bf16(engine, batch, memory::data_type::bf16, opt.actions, rng);
    const auto ours = [&] { net.forward(ws, std::span(obs).first(layout.input_size() * batch), batch); };
    const auto run_f32 = [&] { f32.forward(stream); };
    const auto run_bf16 = [&] { bf16.forward(stream); };
    const double slice = opt.seconds / kRounds / 3;
    std::vector<double> r_ours, r_f32, r_bf16, q_f32, q_bf16;
    for (int round = 0; round < kRounds; ++round) {
      r_ours.push_back(batch / bench::seconds_per_call(ours, slice));
      r_f32.push_back(batch / bench::seconds_per_call(run_f32, slice));
      r_bf16.push_back(batch / bench::seconds_per_call(run_bf16, slice));
      q_f32.push_back(r_f32.back() / r_ours.back());
      q_bf16.push_back(r_bf16.back() / r_ours.back());
    }
    std::printf("%-12d %14.0f %14.0f %14.0f %11.2fx %11.2fx\n", batch, bench::median(r_ours), bench::median(r_f32),
                bench::median(r_bf16), bench::median(q_f32), bench::median(q_bf16));
  }
  train_at_640(opt, engine, stream, net, obs, rng, kRounds);
  std::printf("median of %d rounds; ratios per round, then the median\n", kRounds);
  return 0;
}
