// The first-order optimizers behind runtime::Optimizer: their update rules against the formulas
// (in double), the global-norm clip, the skip on a non-finite gradient, and checkpoint state that
// continues bit for bit and is rejected unchanged when damaged.
#include "xacktr/runtime/optimizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "xacktr/core/error.h"
#include "xacktr/core/rng.h"

namespace xacktr::runtime {
namespace {

nn::Architecture tiny_arch() {
  nn::Architecture a = nn::Architecture::paper(3);
  a.in_channels = 1;
  a.in_height = 8;
  a.in_width = 8;
  a.convs = {{2, 4, 2}};
  a.fc_units = 4;
  return a;
}

// The optimizer's save_state blob.
std::vector<std::uint8_t> state_of(const Optimizer& opt) {
  std::vector<std::uint8_t> blob;
  ByteWriter w(blob);
  opt.save_state(w);
  return blob;
}

std::vector<float> random_values(std::size_t n, std::uint64_t seed, float scale) {
  Rng rng(seed);
  std::vector<float> v(n);
  for (auto& x : v) x = scale * static_cast<float>(rng.normal());
  return v;
}

TrainConfig config_for(OptimizerKind kind) {
  TrainConfig c;
  c.optimizer = kind;
  c.num_envs = 2;
  c.rollout_steps = 2;
  return c;
}

// Three steps of `kind` on fixed gradients, against the same rule in double.
void check_rule(OptimizerKind kind) {
  nn::Network net(tiny_arch());
  Rng init(3);
  net.init(init);
  const TrainConfig c = config_for(kind);
  auto opt = make_optimizer(c, net.layout(), 1);
  ASSERT_EQ(opt->kind(), kind);
  const std::size_t n = net.params().size();
  std::vector<double> w(net.params().begin(), net.params().end());
  std::vector<double> state(n, kind == OptimizerKind::kRmsprop ? 1.0 : 0.0);
  for (int u = 0; u < 3; ++u) {
    const auto g = random_values(n, 10 + u, u == 1 ? 1.0F : 1e-3F);  // update 1 is clipped
    double norm = 0;
    for (const float x : g) norm += static_cast<double>(x) * x;
    norm = std::sqrt(norm);
    const double max_norm = kind == OptimizerKind::kSgd ? c.sgd.max_grad_norm : c.rmsprop.max_grad_norm;
    const double scale = norm > max_norm ? max_norm / norm : 1.0;
    const StepReport r = opt->step(net, g);
    EXPECT_EQ(r.kind, StepReport::Kind::kFirstOrder);
    EXPECT_EQ(r.update_index, u);
    EXPECT_NEAR(r.gradient_norm, norm, 1e-9 * norm);
    EXPECT_NEAR(r.step_scale, scale, 1e-6);
    EXPECT_EQ(u == 1, r.step_scale < 1.0F);
    for (std::size_t i = 0; i < n; ++i) {
      const double gi = scale * g[i];
      if (kind == OptimizerKind::kSgd) {
        state[i] = c.sgd.momentum * state[i] + gi;
        w[i] -= c.sgd.learning_rate * state[i];
      } else {
        state[i] = c.rmsprop.alpha * state[i] + (1.0 - c.rmsprop.alpha) * gi * gi;
        w[i] -= c.rmsprop.learning_rate * gi / std::sqrt(state[i] + c.rmsprop.epsilon);
      }
    }
    for (std::size_t i = 0; i < n; ++i) ASSERT_NEAR(net.params()[i], w[i], 1e-6) << "parameter " << i;
  }
}

TEST(Optimizers, SgdFollowsMomentumSgdOnTheClippedGradient) { check_rule(OptimizerKind::kSgd); }
TEST(Optimizers, RmspropFollowsBaselinesA2cRmsprop) { check_rule(OptimizerKind::kRmsprop); }

TEST(Optimizers, NonFiniteGradientSkipsTheUpdate) {
  for (const OptimizerKind kind : {OptimizerKind::kSgd, OptimizerKind::kRmsprop}) {
    nn::Network net(tiny_arch());
    Rng init(4);
    net.init(init);
    auto opt = make_optimizer(config_for(kind), net.layout(), 1);
    const std::vector<float> before(net.params().begin(), net.params().end());
    auto g = random_values(before.size(), 5, 1e-3F);
    g[7] = std::numeric_limits<float>::quiet_NaN();
    const StepReport r = opt->step(net, g);
    EXPECT_EQ(r.kind, StepReport::Kind::kSkipped);
    EXPECT_FALSE(r.skip_reason.empty());
    EXPECT_TRUE(std::vector<float>(net.params().begin(), net.params().end()) == before);
  }
}

// Save after two steps, load into a fresh optimizer: both continue with identical bits. A state
// of another size or with a NaN is rejected and changes nothing.
TEST(Optimizers, StateRoundTripsBitForBitAndDamageIsRejected) {
  for (const OptimizerKind kind : {OptimizerKind::kSgd, OptimizerKind::kRmsprop}) {
    SCOPED_TRACE(to_string(kind));
    nn::Network a(tiny_arch());
    Rng init(5);
    a.init(init);
    auto opt_a = make_optimizer(config_for(kind), a.layout(), 1);
    const std::size_t n = a.params().size();
    for (int u = 0; u < 2; ++u) (void)opt_a->step(a, random_values(n, 20 + u, 1e-2F));
    const std::vector<std::uint8_t> blob = state_of(*opt_a);

    nn::Network b(tiny_arch());
    b.set_params(a.params());
    auto opt_b = make_optimizer(config_for(kind), b.layout(), 1);
    ByteReader r(blob, "state");
    opt_b->stage_state(r)();
    r.expect_end();
    for (int u = 2; u < 4; ++u) {
      const auto g = random_values(n, 20 + u, 1e-2F);
      EXPECT_EQ(opt_a->step(a, g).update_index, opt_b->step(b, g).update_index);
    }
    EXPECT_TRUE(std::vector<float>(a.params().begin(), a.params().end()) ==
                std::vector<float>(b.params().begin(), b.params().end()));

    std::vector<std::uint8_t> nan_blob = blob;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(nan_blob.data() + 16 + 4 * 3, &nan, sizeof nan);  // after the counter and the count
    for (const auto& damaged : {std::vector<std::uint8_t>(blob.begin(), blob.end() - 4), nan_blob}) {
      const std::vector<std::uint8_t> before = state_of(*opt_b);
      ByteReader dr(damaged, "damaged state");
      EXPECT_THROW((void)opt_b->stage_state(dr), Error);
      EXPECT_TRUE(before == state_of(*opt_b));
    }
  }
}

// A checkpoint with a valid checksum may still hold a negative RMSprop mean square (seen while
// writing fuzz_optimizer_state, whose step property checks it): the next step would take the root
// of a negative number and make every parameter NaN.
TEST(Optimizers, ANegativeRmspropMeanSquareIsRejected) {
  nn::Network net(tiny_arch());
  auto opt = make_optimizer(config_for(OptimizerKind::kRmsprop), net.layout(), 1);
  std::vector<std::uint8_t> blob = state_of(*opt);
  const float negative = -2.0F;
  std::memcpy(blob.data() + 16, &negative, sizeof negative);
  ByteReader r(blob, "state");
  try {
    (void)opt->stage_state(r);
    FAIL() << "accepted a negative mean square";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("a mean square is >= 0"), std::string::npos) << e.what();
  }
  auto sgd = make_optimizer(config_for(OptimizerKind::kSgd), net.layout(), 1);
  ByteReader sr(blob, "sgd state");
  sgd->stage_state(sr)();  // a negative velocity is an SGD state like any other
}

// An update count the next step could not count on from (INT64_MAX + 1 overflows; found by
// fuzz_optimizer_state) is out of range.
TEST(Optimizers, AnUpdateCountAtTheTypesLimitIsRejected) {
  nn::Network net(tiny_arch());
  auto opt = make_optimizer(config_for(OptimizerKind::kSgd), net.layout(), 1);
  std::vector<std::uint8_t> blob = state_of(*opt);
  const std::int64_t huge = std::numeric_limits<std::int64_t>::max();
  std::memcpy(blob.data(), &huge, sizeof huge);
  ByteReader r(blob, "state");
  EXPECT_THROW((void)opt->stage_state(r), Error);
}

TEST(Optimizers, ParseAndNameEveryKind) {
  for (const OptimizerKind k : {OptimizerKind::kKfac, OptimizerKind::kSgd, OptimizerKind::kRmsprop}) {
    EXPECT_EQ(parse_optimizer(to_string(k)), k);
  }
  EXPECT_THROW((void)parse_optimizer("adam"), Error);
}

}  // namespace
}  // namespace xacktr::runtime
