#pragma once
// The paper's network as oneDNN training primitives (fp32), for onednn_bench: forward_training of
// conv 8x8/4 (32) -> conv 4x4/2 (64) -> conv 3x3/1 (64) -> fc 512 -> heads (actions + 1), each
// hidden layer followed by a ReLU primitive, then backward: for every layer the weight and bias
// gradients, and the data gradient of every layer but the first (as nn computes them). Every
// primitive runs in the layouts it prefers; the reorders between them run (and are timed) in each
// pass. The head's output gradient is a fixed random tensor (the loss is not compared).
// Threading: one thread drives it; oneDNN runs each primitive on its OpenMP team.

#include <oneapi/dnnl/dnnl.hpp>
#include <unordered_map>
#include <vector>

#include "xacktr/core/rng.h"

namespace xacktr::bench {

class OneDnnTrainingNetwork {
 public:
  OneDnnTrainingNetwork(const dnnl::engine& engine, int batch, int actions, Rng& rng);
  // One forward_training and one backward pass of the batch.
  void forward_backward(dnnl::stream& stream);

 private:
  using memory = dnnl::memory;
  struct Step {
    dnnl::primitive primitive;
    std::unordered_map<int, memory> args;
  };
  struct Layer {
    memory src, weights, dst;  // dst: before the ReLU
    memory diff_dst;           // the gradient at dst
    memory out, diff_out;      // after the ReLU (dst itself without one) and its gradient
  };
  static void randomize(const memory& m, Rng& rng, float scale);  // uniform in +-scale/2
  memory fill(const memory::desc& desc, Rng& rng, float scale);
  // `from` in layout `desc`: itself, or a new memory and a reorder step appended to `steps`.
  memory in_layout(const memory& from, const memory::desc& desc, std::vector<Step>& steps);
  void add_relu(Layer& layer, std::vector<Step>& backward);
  // The layer's weight-gradient step, and with `data` its data-gradient step into the layer below.
  template <typename WeightsPd, typename DataPd>
  void add_backward(Layer& layer, const WeightsPd& weights_pd, const DataPd* data, std::vector<Step>& backward);
  // Appends the layer run by `fwd` (its memories, forward steps, ReLU and backward steps).
  template <typename ForwardPd, typename WeightsPd, typename DataPd>
  void add_layer(const ForwardPd& fwd, const WeightsPd& weights_pd, const DataPd* data, bool relu, Rng& rng);
  memory::desc add_conv(const memory::desc& src, int filters, int kernel, int stride, Rng& rng);
  memory::desc add_inner_product(const memory::desc& src, int outputs, bool relu, Rng& rng);

  dnnl::engine engine_;
  std::vector<Layer> layers_;
  std::vector<Step> forward_;
  std::vector<std::vector<Step>> backward_;  // per layer, run last layer first
};

}  // namespace xacktr::bench
