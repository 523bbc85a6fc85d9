// BasicWorkspace::gather_examples: a workspace filled from a subset of another workspace's forward
// behaves like a forward on the subset's observations (outputs, K-FAC captures, backward), and bad
// calls throw without changing the workspace.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "nn_test_util.h"
#include "xacktr/core/error.h"
#include "xacktr/nn/network.h"

namespace xacktr::nn {
namespace {

using Mat = Eigen::MatrixXf;

// The paper's conv stack on 4x36x36 (the runtime tests' network): conv1 lowers 15 samples per
// chunk, so a 40-sample source and a 7-sample subset run GEMMs of different widths.
Architecture paper_36() {
  Architecture a = Architecture::paper(5);
  a.in_height = 36;
  a.in_width = 36;
  a.fc_units = 32;
  return a;
}

std::vector<std::uint8_t> subset_obs(const NetworkLayout& layout, const std::vector<std::uint8_t>& obs,
                                     const std::vector<std::uint32_t>& examples) {
  const std::size_t bytes = layout.input_size();
  std::vector<std::uint8_t> out;
  for (const std::uint32_t e : examples) {
    out.insert(out.end(), obs.begin() + static_cast<std::ptrdiff_t>(e * bytes),
               obs.begin() + static_cast<std::ptrdiff_t>((e + 1) * bytes));
  }
  return out;
}

// max |a - b| relative to max(1, max |b|).
double relative_error(const Mat& a, const Mat& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e30;
  if (a.size() == 0) return 0;
  return static_cast<double>((a - b).cwiseAbs().maxCoeff()) / std::max(1.0F, b.cwiseAbs().maxCoeff());
}

struct Snapshot {
  int batch = 0;
  Mat logits;
  std::vector<float> values;
  std::vector<Mat> inputs;
  std::vector<Mat> grads;  // empty when output_grads() is not valid
};

Snapshot snapshot(const NetworkLayout& layout, const Workspace& ws, bool with_grads) {
  Snapshot s{ws.batch(), ws.logits(), {ws.values().begin(), ws.values().end()}, {}, {}};
  for (std::size_t l = 0; l < layout.num_layers(); ++l) {
    s.inputs.emplace_back(ws.layer_inputs(l));
    if (with_grads) s.grads.emplace_back(ws.output_grads(l));
  }
  return s;
}

// Gathered vs direct, for the float network the learner uses. Tolerance 1e-5 relative: the direct
// forward's GEMMs have other widths than the source batch's (conv chunks, fc), which may change
// Eigen's blocking and so the float rounding.
void expect_gather_matches_direct_forward(const Architecture& arch, int source_batch,
                                          const std::vector<std::uint32_t>& examples) {
  Network net(arch);
  testing::init_with_biases(net, 51);
  const NetworkLayout& layout = net.layout();
  const int k = static_cast<int>(examples.size());
  const auto obs = testing::random_obs(layout, source_batch, 52);
  Workspace source(layout, source_batch, WorkspaceMode::kTraining);
  net.forward(source, obs, source_batch);

  Workspace direct(layout, k, WorkspaceMode::kTraining);
  net.forward(direct, subset_obs(layout, obs, examples), k);

  // Larger than needed, and holding another batch's forward and backward beforehand: nothing of
  // that may survive the gather.
  Workspace gathered(layout, k + 3, WorkspaceMode::kTraining);
  const auto stale_obs = testing::random_obs(layout, k + 3, 53);
  net.forward(gathered, stale_obs, k + 3);
  const auto stale_d = testing::random_vector<float>(static_cast<std::size_t>(layout.num_actions() * (k + 3)), 54);
  net.backward(gathered, stale_d, {}, {}, {.param_grads = false});
  gathered.gather_examples(source, examples);
  ASSERT_EQ(gathered.batch(), k);
  EXPECT_THROW((void)gathered.output_grads(0), Error);  // needs a backward after the gather

  EXPECT_LE(relative_error(gathered.logits(), direct.logits()), 1e-5);
  for (int i = 0; i < k; ++i) {
    EXPECT_NEAR(gathered.values()[static_cast<std::size_t>(i)], direct.values()[static_cast<std::size_t>(i)],
                1e-5 * (1 + std::abs(direct.values()[static_cast<std::size_t>(i)])));
  }
  // Example i of the gather is example examples[i] of the source, exactly (a copy).
  for (int i = 0; i < k; ++i) {
    const auto e = static_cast<Eigen::Index>(examples[static_cast<std::size_t>(i)]);
    EXPECT_EQ(Mat(gathered.logits().col(i)), Mat(source.logits().col(e))) << "example " << i;
    EXPECT_EQ(gathered.values()[static_cast<std::size_t>(i)], source.values()[static_cast<std::size_t>(e)]);
  }

  // The sampled-Fisher backward (G side only), then a full backward with parameter gradients.
  const auto d_logits = testing::random_vector<float>(static_cast<std::size_t>(layout.num_actions() * k), 55);
  const auto d_values = testing::random_vector<float>(static_cast<std::size_t>(k), 56);
  net.backward(direct, d_logits, d_values, {}, {.param_grads = false});
  net.backward(gathered, d_logits, d_values, {}, {.param_grads = false});
  for (std::size_t l = 0; l < layout.num_layers(); ++l) {
    const LayerInfo& info = layout.layer(l);
    EXPECT_LE(relative_error(gathered.layer_inputs(l), direct.layer_inputs(l)), 1e-5) << info.name;
    EXPECT_LE(relative_error(gathered.output_grads(l), direct.output_grads(l)), 1e-5) << info.name;
    EXPECT_TRUE(gathered.layer_inputs(l).col(info.in_dim).isOnes()) << info.name;
    // The rows of example i are the source's rows of examples[i], exactly.
    const auto loc = static_cast<Eigen::Index>(info.locations);
    for (int i = 0; i < k; ++i) {
      const auto e = static_cast<Eigen::Index>(examples[static_cast<std::size_t>(i)]);
      EXPECT_EQ(Mat(gathered.layer_inputs(l).middleRows(i * loc, loc)),
                Mat(source.layer_inputs(l).middleRows(e * loc, loc)))
          << info.name << " example " << i;
    }
  }
  std::vector<float> g_direct(net.params().size());
  std::vector<float> g_gathered(net.params().size());
  net.backward(direct, d_logits, d_values, g_direct);
  net.backward(gathered, d_logits, d_values, g_gathered);
  float scale = 1;
  for (const float g : g_direct) scale = std::max(scale, std::abs(g));
  for (std::size_t i = 0; i < g_direct.size(); ++i) EXPECT_NEAR(g_gathered[i], g_direct[i], 1e-5 * scale) << i;
}

TEST(GatherExamples, SmallNetworkMatchesAForwardOnTheSubset) {
  expect_gather_matches_direct_forward(testing::small_arch(), 12, {7, 0, 11, 3, 3, 8});
}

TEST(GatherExamples, PaperConvStackMatchesAForwardOnTheSubset) {
  expect_gather_matches_direct_forward(paper_36(), 40, {2, 5, 9, 17, 18, 30, 39});
}

// An inference workspace takes the outputs (logits, values) from a training source; a training
// workspace cannot take them from an inference source (which keeps no patches).
TEST(GatherExamples, InferenceDestinationGetsTheOutputs) {
  Network net(testing::small_arch());
  testing::init_with_biases(net, 61);
  const NetworkLayout& layout = net.layout();
  const auto obs = testing::random_obs(layout, 9, 62);
  Workspace source(layout, 9, WorkspaceMode::kTraining);
  net.forward(source, obs, 9);
  const std::vector<std::uint32_t> examples{8, 1, 4};
  Workspace direct(layout, 3, WorkspaceMode::kInference);
  net.forward(direct, subset_obs(layout, obs, examples), 3);
  Workspace gathered(layout, 3, WorkspaceMode::kInference);
  gathered.gather_examples(source, examples);
  ASSERT_EQ(gathered.batch(), 3);
  EXPECT_LE(relative_error(gathered.logits(), direct.logits()), 1e-5);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(gathered.values()[i], direct.values()[i], 1e-5);

  Workspace inference_source(layout, 9, WorkspaceMode::kInference);
  net.forward(inference_source, obs, 9);
  Workspace again(layout, 3, WorkspaceMode::kInference);
  again.gather_examples(inference_source, examples);
  EXPECT_EQ(Mat(again.logits()), Mat(gathered.logits()));
  Workspace training(layout, 3, WorkspaceMode::kTraining);
  try {
    training.gather_examples(inference_source, examples);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("training source"), std::string::npos) << e.what();
  }
  EXPECT_EQ(training.batch(), 0);
}

// Every rejected call throws kInvalidArgument naming the problem and leaves the destination as it
// was: batch, outputs, layer inputs and the still-valid output gradients of its last backward.
TEST(GatherExamples, BadCallsThrowAndLeaveTheWorkspaceUnchanged) {
  Network net(testing::small_arch());
  testing::init_with_biases(net, 71);
  const NetworkLayout& layout = net.layout();
  const auto obs = testing::random_obs(layout, 10, 72);
  Workspace source(layout, 10, WorkspaceMode::kTraining);
  net.forward(source, obs, 10);
  Workspace ws(layout, 4, WorkspaceMode::kTraining);
  ws.gather_examples(source, std::vector<std::uint32_t>{9, 2, 5});
  const auto d_logits = testing::random_vector<float>(static_cast<std::size_t>(layout.num_actions() * 3), 73);
  net.backward(ws, d_logits, {}, {}, {.param_grads = false});
  const Snapshot before = snapshot(layout, ws, true);

  Architecture other_arch = testing::small_arch();
  other_arch.fc_units = 8;
  const Network other_net(other_arch);
  Workspace other(other_net.layout(), 10, WorkspaceMode::kTraining);
  other_net.forward(other, testing::random_obs(other_net.layout(), 10, 74), 10);
  const Workspace never_forwarded(layout, 10, WorkspaceMode::kTraining);

  struct Case {
    const char* what;
    const Workspace* from;
    std::vector<std::uint32_t> examples;
    const char* message;
  };
  const std::vector<Case> cases{
      {"index == source batch", &source, {0, 10}, "index 10 (entry 1) outside the source batch 0..9"},
      {"huge index", &source, {4294967295U}, "index 4294967295 (entry 0)"},
      {"too many examples", &source, {0, 1, 2, 3, 4}, "5 examples outside 1..4"},
      {"no examples", &source, {}, "0 examples outside 1..4"},
      {"another architecture", &other, {0, 1}, "another architecture"},
      {"source without a forward", &never_forwarded, {0}, "before any forward"},
      {"itself", &ws, {0}, "itself"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    try {
      ws.gather_examples(*c.from, c.examples);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
    const Snapshot after = snapshot(layout, ws, true);
    ASSERT_EQ(after.batch, before.batch);
    EXPECT_EQ(after.logits, before.logits);
    EXPECT_EQ(after.values, before.values);
    for (std::size_t l = 0; l < layout.num_layers(); ++l) {
      EXPECT_EQ(after.inputs[l], before.inputs[l]) << layout.layer(l).name;
      EXPECT_EQ(after.grads[l], before.grads[l]) << layout.layer(l).name;
    }
  }
}

}  // namespace
}  // namespace xacktr::nn
