#include "xacktr/nn/network.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "nn_test_util.h"
#include "xacktr/core/error.h"

namespace xacktr::nn {
namespace {

using testing::init_with_biases;
using testing::random_obs;
using testing::random_vector;
using testing::small_arch;

// The scalar objective sum(c_logits .* logits) + sum(c_values .* values) of one forward.
double objective(const BasicNetwork<double>& net, BasicWorkspace<double>& ws, const std::vector<std::uint8_t>& obs,
                 int batch, const std::vector<double>& c_logits, const std::vector<double>& c_values) {
  net.forward(ws, obs, batch);
  double sum = 0;
  const auto logits = ws.logits();
  for (Eigen::Index i = 0; i < logits.size(); ++i) sum += c_logits[static_cast<std::size_t>(i)] * logits.data()[i];
  for (int n = 0; n < batch; ++n)
    sum += c_values[static_cast<std::size_t>(n)] * ws.values()[static_cast<std::size_t>(n)];
  return sum;
}

// Central differences against backward() for every parameter, per layer. The network is piecewise
// linear in any single parameter, so differences are exact away from ReLU kinks.
TEST(NetworkGradient, EveryParameterOfEveryLayerMatchesFiniteDifferences) {
  BasicNetwork<double> net(small_arch());
  init_with_biases(net, 7);
  const int batch = 3;
  BasicWorkspace<double> ws(net.layout(), batch, WorkspaceMode::kTraining);
  const auto obs = random_obs(net.layout(), batch, 11);
  const auto c_logits = random_vector<double>(static_cast<std::size_t>(3 * batch), 12);
  const auto c_values = random_vector<double>(batch, 13);
  std::vector<double> grads(net.params().size());
  net.forward(ws, obs, batch);
  net.backward(ws, c_logits, c_values, grads);

  const double h = 1e-5;
  for (std::size_t l = 0; l < net.layout().num_layers(); ++l) {
    const LayerInfo& info = net.layout().layer(l);
    double max_err = 0;
    double max_grad = 0;
    for (std::size_t p = info.param_offset; p < info.param_offset + info.param_count(); ++p) {
      const double saved = net.params()[p];
      net.params()[p] = saved + h;
      const double up = objective(net, ws, obs, batch, c_logits, c_values);
      net.params()[p] = saved - h;
      const double down = objective(net, ws, obs, batch, c_logits, c_values);
      net.params()[p] = saved;
      const double fd = (up - down) / (2 * h);
      max_err = std::max(max_err, std::abs(fd - grads[p]));
      max_grad = std::max(max_grad, std::abs(grads[p]));
    }
    EXPECT_LT(max_err, 1e-7 * std::max(1.0, max_grad)) << info.name;
    EXPECT_GT(max_grad, 1e-6) << info.name << ": gradient is all zero, the check would be vacuous";
  }
}

TEST(NetworkGradient, AccumulateAddsAndValueGradientsMayBeOmitted) {
  BasicNetwork<double> net(small_arch());
  init_with_biases(net, 1);
  const int batch = 2;
  BasicWorkspace<double> ws(net.layout(), batch, WorkspaceMode::kTraining);
  const auto obs = random_obs(net.layout(), batch, 2);
  const auto c_logits = random_vector<double>(6, 3);
  const std::vector<double> zeros(batch, 0.0);
  const auto c_values = random_vector<double>(batch, 4);
  std::vector<double> g_logits_only(net.params().size()), g_with_zero(net.params().size()),
      g_values(net.params().size()), g_sum(net.params().size());
  net.forward(ws, obs, batch);
  net.backward(ws, c_logits, {}, g_logits_only);
  net.backward(ws, c_logits, zeros, g_with_zero);
  EXPECT_EQ(g_logits_only, g_with_zero);
  net.backward(ws, std::vector<double>(6, 0.0), c_values, g_values);
  net.backward(ws, c_logits, {}, g_sum);
  net.backward(ws, std::vector<double>(6, 0.0), c_values, g_sum, {.accumulate = true});
  for (std::size_t i = 0; i < g_sum.size(); ++i) EXPECT_NEAR(g_sum[i], g_logits_only[i] + g_values[i], 1e-12);
  // param_grads = false leaves the buffer alone but still yields the G side.
  std::vector<double> untouched(net.params().size(), 5.0);
  net.backward(ws, c_logits, c_values, untouched, {.param_grads = false});
  EXPECT_EQ(untouched, std::vector<double>(net.params().size(), 5.0));
  EXPECT_EQ(ws.output_grads(net.layout().policy_layer()).rows(), batch);
}

TEST(Network, FloatMatchesDoubleAndBatchRowsAreIndependent) {
  BasicNetwork<double> netd(small_arch());
  init_with_biases(netd, 5);
  Network netf(small_arch());
  for (std::size_t i = 0; i < netd.params().size(); ++i) netf.params()[i] = static_cast<float>(netd.params()[i]);
  const int batch = 4;
  const auto obs = random_obs(netd.layout(), batch, 6);
  BasicWorkspace<double> wsd(netd.layout(), batch, WorkspaceMode::kTraining);
  Workspace wsf(netf.layout(), batch, WorkspaceMode::kInference);
  netd.forward(wsd, obs, batch);
  netf.forward(wsf, obs, batch);
  for (Eigen::Index i = 0; i < wsd.logits().size(); ++i)
    EXPECT_NEAR(wsf.logits().data()[i], wsd.logits().data()[i], 1e-5);
  for (int n = 0; n < batch; ++n) EXPECT_NEAR(wsf.values()[n], wsd.values()[n], 1e-5);
  // Sample 2 alone gives the same outputs as inside the batch.
  const std::size_t in = netd.layout().input_size();
  const std::vector<std::uint8_t> one(obs.begin() + 2 * static_cast<std::ptrdiff_t>(in),
                                      obs.begin() + 3 * static_cast<std::ptrdiff_t>(in));
  const Eigen::MatrixXd batch_logits = wsd.logits();
  const double batch_value = wsd.values()[2];
  netd.forward(wsd, one, 1);
  EXPECT_TRUE(wsd.logits().col(0).isApprox(batch_logits.col(2), 1e-12));
  EXPECT_NEAR(wsd.values()[0], batch_value, 1e-12);
}

TEST(Network, RejectsBadSizesAndInferenceBackward) {
  Network net(small_arch());
  Workspace ws(net.layout(), 2, WorkspaceMode::kInference);
  const auto obs = random_obs(net.layout(), 2, 1);
  EXPECT_THROW(net.forward(ws, obs, 3), Error);
  EXPECT_THROW(net.forward(ws, std::span(obs).first(10), 2), Error);
  net.forward(ws, obs, 2);
  std::vector<float> grads(net.params().size());
  EXPECT_THROW(net.backward(ws, std::vector<float>(6), {}, grads), Error);
  EXPECT_THROW(net.set_params(std::vector<float>(3)), Error);
  Architecture bad = small_arch();
  bad.convs[2].kernel = 9;  // does not fit the 3x3 map
  EXPECT_THROW(Network{bad}, Error);
  bad = small_arch();
  bad.num_actions = 0;
  EXPECT_THROW(Network{bad}, Error);
}

TEST(Network, PaperLayoutShapes) {
  const NetworkLayout layout(Architecture::paper(18));
  ASSERT_EQ(layout.num_layers(), 6U);
  EXPECT_EQ(layout.layer(0).in_dim, 256);
  EXPECT_EQ(layout.layer(0).locations, 400);
  EXPECT_EQ(layout.layer(1).in_dim, 512);
  EXPECT_EQ(layout.layer(1).locations, 81);
  EXPECT_EQ(layout.layer(2).in_dim, 576);
  EXPECT_EQ(layout.layer(2).locations, 49);
  EXPECT_EQ(layout.layer(3).in_dim, 3136);
  EXPECT_EQ(layout.layer(3).out_dim, 512);
  EXPECT_EQ(layout.layer(4).out_dim, 18);
  EXPECT_EQ(layout.layer(5).out_dim, 1);
  EXPECT_EQ(layout.param_count(), 32U * 257 + 64U * 513 + 64U * 577 + 512U * 3137 + 18U * 513 + 513);
  EXPECT_EQ(layout.input_size(), 4U * 84 * 84);
}

// Threaded use: two threads run forwards on one shared, immutable network with their own
// workspaces; results equal the single-threaded ones.
TEST(Network, ConcurrentForwardsOnSharedParameters) {
  Network net(small_arch());
  Rng rng(3);
  net.init(rng);
  const int batch = 5;
  const auto obs_a = random_obs(net.layout(), batch, 1);
  const auto obs_b = random_obs(net.layout(), batch, 2);
  Workspace ref(net.layout(), batch, WorkspaceMode::kInference);
  net.forward(ref, obs_a, batch);
  const Eigen::MatrixXf want_a = ref.logits();
  net.forward(ref, obs_b, batch);
  const Eigen::MatrixXf want_b = ref.logits();
  Eigen::MatrixXf got_a, got_b;
  std::thread t1([&] {
    Workspace ws(net.layout(), batch, WorkspaceMode::kInference);
    for (int i = 0; i < 20; ++i) net.forward(ws, obs_a, batch);
    got_a = ws.logits();
  });
  std::thread t2([&] {
    Workspace ws(net.layout(), batch, WorkspaceMode::kTraining);
    std::vector<float> grads(net.params().size());
    for (int i = 0; i < 20; ++i) {
      net.forward(ws, obs_b, batch);
      net.backward(ws, std::vector<float>(3 * batch, 1.0F), {}, grads);
    }
    got_b = ws.logits();
  });
  t1.join();
  t2.join();
  EXPECT_EQ(got_a, want_a);
  EXPECT_EQ(got_b, want_b);
}

}  // namespace
}  // namespace xacktr::nn

namespace xacktr::nn {
namespace {

// Forwards of consecutive parts into one workspace (what the synchronous inference thread writes
// into the learner's) are, bit for bit, each part's forward alone, and leave the workspace as one
// forward of the whole would (up to float rounding: its GEMMs are of another size), so that a
// backward over the whole batch works on them. Both the tiny net and the paper's conv stack.
void expect_parts_are_their_own_forwards(const Architecture& arch, int part, int parts, int threads) {
  Network net(arch);
  init_with_biases(net, 41);
  net.set_threads(threads);
  const int batch = part * parts;
  const auto obs = random_obs(net.layout(), batch, 42);
  const std::size_t in = net.layout().input_size();
  Workspace whole(net.layout(), batch, WorkspaceMode::kTraining);
  Workspace in_parts(net.layout(), batch, WorkspaceMode::kTraining);
  Workspace alone(net.layout(), part, WorkspaceMode::kTraining);
  net.forward(whole, obs, batch);
  for (int k = 0; k < parts; ++k) {
    net.forward(in_parts, std::span(obs).subspan(k * part * in, part * in), part, k * part);
    EXPECT_EQ(in_parts.batch(), (k + 1) * part);
  }
  const auto a = static_cast<Eigen::Index>(net.layout().num_actions());
  for (int k = 0; k < parts; ++k) {
    net.forward(alone, std::span(obs).subspan(k * part * in, part * in), part);
    const Eigen::MatrixXf got = in_parts.logits().middleCols(k * part, part);
    EXPECT_TRUE((got.array() == Eigen::MatrixXf(alone.logits()).array()).all()) << "part " << k;
    for (int s = 0; s < part; ++s) EXPECT_EQ(in_parts.values()[k * part + s], alone.values()[s]);
    for (std::size_t l = 0; l < net.layout().num_layers(); ++l) {
      const auto rows = alone.layer_inputs(l).rows();
      const Eigen::MatrixXf mine = in_parts.layer_inputs(l).middleRows(k * rows, rows);
      EXPECT_TRUE((mine.array() == Eigen::MatrixXf(alone.layer_inputs(l)).array()).all()) << "layer " << l;
    }
  }
  EXPECT_TRUE(Eigen::MatrixXf(in_parts.logits()).isApprox(Eigen::MatrixXf(whole.logits()), 1e-5F));
  EXPECT_EQ(Eigen::MatrixXf(in_parts.logits()).rows(), a);
  const auto d_logits = random_vector<float>(static_cast<std::size_t>(a * batch), 43);
  std::vector<float> g_parts(net.params().size()), g_whole(net.params().size());
  net.backward(in_parts, d_logits, {}, g_parts);
  net.backward(whole, d_logits, {}, g_whole);
  double diff = 0, norm = 0;
  for (std::size_t i = 0; i < g_whole.size(); ++i) {
    diff += std::pow(g_parts[i] - g_whole[i], 2);
    norm += std::pow(g_whole[i], 2);
  }
  EXPECT_LT(std::sqrt(diff), 1e-4 * std::sqrt(norm));
}

TEST(Network, ForwardInPartsIsEachPartsOwnForward) {
  expect_parts_are_their_own_forwards(small_arch(), 3, 4, 1);
  expect_parts_are_their_own_forwards(small_arch(), 3, 4, 2);
#if !defined(__SANITIZE_THREAD__)
  expect_parts_are_their_own_forwards(Architecture::paper(6), 8, 3, 2);
#endif
}

TEST(Network, ForwardPartsOutsideTheWorkspaceAreRejected) {
  Network net(small_arch());
  Workspace ws(net.layout(), 4, WorkspaceMode::kTraining);
  const auto obs = random_obs(net.layout(), 2, 1);
  EXPECT_THROW(net.forward(ws, obs, 2, 3), Error);  // samples 3..4 of 0..3
  EXPECT_THROW(net.forward(ws, obs, 2, -1), Error);
  net.forward(ws, obs, 2, 2);
  EXPECT_EQ(ws.batch(), 4);
}

// Chunked lowering (one sample per chunk, threads splitting chunks) gives the same outputs, K-FAC
// captures and gradients as one chunk for the whole batch.
TEST(Network, ChunkedLoweringMatchesWholeBatch) {
  BasicNetwork<double> net(testing::small_arch());
  testing::init_with_biases(net, 31);
  const int batch = 7;
  const auto obs = testing::random_obs(net.layout(), batch, 32);
  const auto d_logits = testing::random_vector<double>(static_cast<std::size_t>(3 * batch), 33);
  const auto d_values = testing::random_vector<double>(batch, 34);
  BasicWorkspace<double> whole(net.layout(), batch, WorkspaceMode::kTraining, 1 << 30);
  BasicWorkspace<double> chunked(net.layout(), batch, WorkspaceMode::kTraining, 1);
  BasicWorkspace<double> infer(net.layout(), batch, WorkspaceMode::kInference, 1);
  std::vector<double> g_whole(net.params().size()), g_chunked(net.params().size());
  net.forward(whole, obs, batch);
  net.backward(whole, d_logits, d_values, g_whole);
  net.forward(chunked, obs, batch);
  net.backward(chunked, d_logits, d_values, g_chunked);
  net.forward(infer, obs, batch);
  EXPECT_TRUE(Eigen::MatrixXd(chunked.logits()).isApprox(Eigen::MatrixXd(whole.logits()), 1e-13));
  EXPECT_TRUE(Eigen::MatrixXd(infer.logits()).isApprox(Eigen::MatrixXd(whole.logits()), 1e-13));
  for (int s = 0; s < batch; ++s) EXPECT_NEAR(infer.values()[s], whole.values()[s], 1e-13);
  for (std::size_t l = 0; l < net.layout().num_layers(); ++l) {
    EXPECT_TRUE(Eigen::MatrixXd(chunked.layer_inputs(l)).isApprox(Eigen::MatrixXd(whole.layer_inputs(l)), 1e-13));
    EXPECT_TRUE(Eigen::MatrixXd(chunked.output_grads(l)).isApprox(Eigen::MatrixXd(whole.output_grads(l)), 1e-13));
  }
  for (std::size_t i = 0; i < g_whole.size(); ++i) EXPECT_NEAR(g_chunked[i], g_whole[i], 1e-12);
}

}  // namespace
}  // namespace xacktr::nn

namespace xacktr::nn {
namespace {

// Large enough that every layer's work is split across threads (when built with OpenMP): the
// split forward, the per-thread partial weight gradients and their reduction agree with one thread.
TEST(Network, ThreadSplitMatchesOneThread) {
  BasicNetwork<double> net(testing::small_arch());
  testing::init_with_biases(net, 41);
  const int batch = 700;
  const auto obs = testing::random_obs(net.layout(), batch, 42);
  const auto d_logits = testing::random_vector<double>(static_cast<std::size_t>(3 * batch), 43);
  const auto d_values = testing::random_vector<double>(batch, 44);
  BasicWorkspace<double> ws(net.layout(), batch, WorkspaceMode::kTraining);
  std::vector<double> g1(net.params().size()), g2(net.params().size());
  net.set_threads(1);
  net.forward(ws, obs, batch);
  const Eigen::MatrixXd logits1 = ws.logits();
  net.backward(ws, d_logits, d_values, g1);
  net.set_threads(2);
  net.forward(ws, obs, batch);
  net.backward(ws, d_logits, d_values, g2);
  EXPECT_TRUE(Eigen::MatrixXd(ws.logits()).isApprox(logits1, 1e-13));
  for (std::size_t i = 0; i < g1.size(); ++i) EXPECT_NEAR(g2[i], g1[i], 1e-10 * (1 + std::abs(g1[i])));
  net.backward(ws, d_logits, d_values, g2, {.accumulate = true});
  for (std::size_t i = 0; i < g1.size(); ++i) EXPECT_NEAR(g2[i], 2 * g1[i], 1e-10 * (1 + std::abs(g1[i])));
}

}  // namespace
}  // namespace xacktr::nn
