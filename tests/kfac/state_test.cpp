// Numerical safety (non-finite inputs change nothing), bit-identical continuation after
// save_state / load_state, rejection of damaged state blobs, and the background refresh thread
// (results bit-identical to inline refreshes; runs under ThreadSanitizer).
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "kfac_test_util.h"
#include "xacktr/core/error.h"
#include "xacktr/kfac/kfac_optimizer.h"

namespace xacktr::kfac {
namespace {

using testing::random_inputs;
using testing::random_rows;

const std::vector<LayerShape> kNet = {
    {LayerKind::kConv, 10, 4, 9, "conv"},            // eigen path
    {LayerKind::kFullyConnected, 13, 6, 1, "fc"},    // Cholesky path (eigen_max_dim 12)
    {LayerKind::kFullyConnected, 7, 3, 1, "head"},   // eigen path
    {LayerKind::kFullyConnected, 41, 5, 1, "wide"},  // low-rank A path (rank 10 + 4 < 41; fc: 14 >= 13)
};

KfacConfig net_config(bool background) {
  KfacConfig c;
  c.background_refresh = background;
  c.cold_iterations = 3;
  c.refresh_interval_updates = 4;
  c.refresh_lag_updates = 3;
  c.eigen_max_dim = 12;
  c.low_rank_a_rank = 10;
  c.low_rank_oversampling = 4;
  c.lr_decay_updates = 1000;
  return c;
}

// A deterministic stream of statistics and gradients for kNet, and the weights they train.
struct Driver {
  Rng rng{41};
  std::vector<RowMatrixXf> weights;
  Driver() {
    for (const auto& s : kNet) weights.push_back(random_rows(rng, s.out, s.in_with_bias, 0.1F));
  }
  UpdateReport update(KfacOptimizer& opt) {
    const int n = 5;
    for (std::size_t i = 0; i < kNet.size(); ++i) {
      const auto rows = static_cast<Eigen::Index>(n) * kNet[i].spatial_locations;
      EXPECT_TRUE(opt.accumulate_statistics(static_cast<int>(i), random_inputs(rng, rows, kNet[i].in_with_bias),
                                            random_rows(rng, rows, kNet[i].out, 0.3F), n));
    }
    std::vector<RowMatrixXf> grads;
    std::vector<ConstMatrixView> g;
    std::vector<MatrixView> w;
    for (std::size_t i = 0; i < kNet.size(); ++i) grads.push_back(random_rows(rng, kNet[i].out, kNet[i].in_with_bias));
    for (std::size_t i = 0; i < kNet.size(); ++i) {
      g.emplace_back(grads[i].data(), grads[i].rows(), grads[i].cols());
      w.emplace_back(weights[i].data(), weights[i].rows(), weights[i].cols());
    }
    return opt.step(g, w);
  }
};

std::vector<std::uint8_t> state_of(const KfacOptimizer& opt) {
  std::vector<std::uint8_t> bytes;
  ByteWriter out(bytes);
  opt.save_state(out);
  return bytes;
}

TEST(KfacSafety, NonFiniteStatisticsChangeNothing) {
  Rng rng(42);
  KfacConfig config = net_config(false);
  config.stats_conv_location_stride = 1;  // every row is read (strided A ignores unused rows)
  KfacOptimizer opt(kNet, config);
  Driver d;
  (void)d.update(opt);
  const auto before = state_of(opt);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  RowMatrixXf a = random_inputs(rng, 9, 10), g = random_rows(rng, 9, 4);
  a(2, 3) = nan;
  EXPECT_FALSE(opt.accumulate_statistics(0, a, g, 1));
  a(2, 3) = 0.0F;
  g(4, 1) = inf;
  EXPECT_FALSE(opt.accumulate_statistics(0, a, g, 1));
  g(4, 1) = 0.0F;
  a(1, 1) = 3e30F;  // finite input whose covariance overflows
  EXPECT_FALSE(opt.accumulate_statistics(0, a, g, 1));
  EXPECT_EQ(state_of(opt), before);
}

TEST(KfacSafety, NonFiniteGradientSkipsTheUpdate) {
  KfacOptimizer opt(kNet, net_config(false));
  Driver d;
  for (int u = 0; u < 6; ++u) (void)d.update(opt);  // into the K-FAC phase
  const auto weights_before = d.weights;
  std::vector<Eigen::MatrixXf> velocity_before;
  for (int i = 0; i < 3; ++i) velocity_before.push_back(opt.velocity(i));
  const Eigen::MatrixXf a_before = opt.factors(1).a();
  std::vector<RowMatrixXf> grads;
  std::vector<ConstMatrixView> g;
  std::vector<MatrixView> w;
  for (const auto& s : kNet) grads.push_back(RowMatrixXf::Ones(s.out, s.in_with_bias));
  grads[1](2, 2) = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < kNet.size(); ++i) {
    g.emplace_back(grads[i].data(), grads[i].rows(), grads[i].cols());
    w.emplace_back(d.weights[i].data(), d.weights[i].rows(), d.weights[i].cols());
  }
  const UpdateReport r = opt.step(g, w);
  EXPECT_EQ(r.kind, UpdateReport::Kind::kSkipped);
  EXPECT_NE(r.skip_reason.find("non-finite gradient"), std::string::npos);
  EXPECT_EQ(opt.update_count(), 7);  // the schedule advances
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(d.weights[static_cast<std::size_t>(i)], weights_before[static_cast<std::size_t>(i)]);
    EXPECT_EQ(opt.velocity(i), velocity_before[static_cast<std::size_t>(i)]);
  }
  EXPECT_EQ(opt.factors(1).a(), a_before);
  // A huge finite gradient whose update overflows is skipped as well.
  for (auto& m : grads) m.setConstant(3e38F);
  const UpdateReport huge = opt.step(g, w);
  EXPECT_EQ(huge.kind, UpdateReport::Kind::kSkipped);
  EXPECT_EQ(d.weights[0], weights_before[0]);
}

// Run 21 updates straight; or 10, save, load into a fresh optimizer, 11 more. Weights and the
// final state must be bit-identical. With background refreshes a job is in flight at the save.
void check_continuation(bool background) {
  KfacOptimizer straight(kNet, net_config(background));
  EXPECT_EQ(straight.inverse_method(0), InverseMethod::kEigenExactDamping);
  EXPECT_EQ(straight.inverse_method(1), InverseMethod::kCholeskyFactoredDamping);
  EXPECT_EQ(straight.inverse_method(3), InverseMethod::kLowRankFactoredDamping);
  Driver ds;
  std::vector<UpdateReport::Kind> kinds;
  for (int u = 0; u < 21; ++u) kinds.push_back(ds.update(straight).kind);
  EXPECT_EQ(kinds[2], UpdateReport::Kind::kColdSgd);
  EXPECT_EQ(kinds[3], UpdateReport::Kind::kKfac);

  Driver dr;
  std::vector<std::uint8_t> saved;
  {
    KfacOptimizer first(kNet, net_config(background));
    for (int u = 0; u < 10; ++u) (void)dr.update(first);  // request at 8, consumed at 11
    saved = state_of(first);
  }
  KfacOptimizer resumed(kNet, net_config(background));
  ByteReader in(saved, "kfac state");
  resumed.load_state(in);
  in.expect_end();
  for (int u = 10; u < 21; ++u) (void)dr.update(resumed);
  for (std::size_t i = 0; i < kNet.size(); ++i) EXPECT_EQ(dr.weights[i], ds.weights[i]) << kNet[i].name;
  EXPECT_EQ(state_of(resumed), state_of(straight));
}

TEST(KfacState, SaveLoadContinuesBitIdentically) { check_continuation(false); }
TEST(KfacState, SaveLoadContinuesBitIdenticallyWithBackgroundRefresh) { check_continuation(true); }

TEST(KfacState, DamagedStateIsRejectedAndChangesNothing) {
  KfacOptimizer source(kNet, net_config(false));
  Driver d;
  for (int u = 0; u < 9; ++u) (void)d.update(source);
  const auto good = state_of(source);
  KfacOptimizer target(kNet, net_config(false));
  Driver d2;
  (void)d2.update(target);
  const auto before = state_of(target);
  auto expect_rejected = [&](const std::vector<std::uint8_t>& blob) {
    ByteReader in(blob, "ckpt/run.ckpt (kfac)");
    try {
      target.load_state(in);
      in.expect_end();
      ADD_FAILURE() << "accepted a damaged blob";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
      EXPECT_NE(std::string(e.what()).find("ckpt/run.ckpt (kfac)"), std::string::npos) << e.what();
    }
    EXPECT_EQ(state_of(target), before);
  };
  expect_rejected(std::vector<std::uint8_t>(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2)));
  auto wrong_version = good;
  wrong_version[0] = 9;
  expect_rejected(wrong_version);
  // An older version (3: before the dense G inverse and the warm-start basis) is rejected with a clear message.
  auto old_version = good;
  old_version[0] = 3;
  expect_rejected(old_version);
  try {
    ByteReader in(old_version, "ckpt/run.ckpt (kfac)");
    target.load_state(in);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kfac state version 3, this build reads only versions 4 to 5 (an older"),
              std::string::npos)
        << e.what();
  }
  auto nan_factor = good;
  // First A-factor value of layer 0: after version, count, 4 x 13-byte shapes, 2 counters,
  // batches, scale.
  const std::size_t a0 = 4 + 4 + 4 * 13 + 8 + 8 + 8 + 8;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan_factor.data() + a0, &nan, sizeof nan);
  expect_rejected(nan_factor);
  // A factor whose upper triangle is not the mirror of its lower one (save writes it symmetric).
  auto asymmetric = good;
  const float off = 0.5F;
  std::memcpy(asymmetric.data() + a0 + 10 * sizeof(float), &off, sizeof off);  // A(0, 1) of the 10 x 10 A
  expect_rejected(asymmetric);
  // A state of another architecture.
  KfacOptimizer other({{LayerKind::kFullyConnected, 5, 2, 1, "x"}}, net_config(false));
  expect_rejected(state_of(other));
}

// Drives `x` and `y` through 30 updates of the same stream, `around_y` called before and after
// each of y's updates, and expects identical refreshes, scales, weights and states.
template <typename AroundY>
void expect_lockstep(KfacOptimizer& x, KfacOptimizer& y, AroundY&& around_y) {
  Driver dx, dy;
  for (int u = 0; u < 30; ++u) {
    const UpdateReport rx = dx.update(x);
    around_y();
    const UpdateReport ry = dy.update(y);
    around_y();
    EXPECT_EQ(rx.refreshed, ry.refreshed) << u;
    EXPECT_EQ(rx.step_scale, ry.step_scale) << u;
  }
  for (std::size_t i = 0; i < kNet.size(); ++i) EXPECT_EQ(dx.weights[i], dy.weights[i]);
  EXPECT_EQ(state_of(x), state_of(y));
}

// The background thread computes exactly what the inline refresh computes, at the same updates.
TEST(KfacBackground, RefreshThreadGivesBitIdenticalResultsToInline) {
  KfacOptimizer inline_opt(kNet, net_config(false));
  KfacOptimizer threaded(kNet, net_config(true));
  expect_lockstep(inline_opt, threaded, [] {});
}

// finish_background_refresh() at any update (benchmarks call it between timed blocks) waits for
// the job in flight without changing which preconditioner is used when.
TEST(KfacBackground, FinishingARefreshEarlyChangesNothing) {
  KfacOptimizer plain(kNet, net_config(true));
  KfacOptimizer finished(kNet, net_config(true));
  expect_lockstep(plain, finished, [&] { finished.finish_background_refresh(); });
}

// Destroying an optimizer with a refresh in flight joins the worker cleanly.
TEST(KfacBackground, DestructionWithARefreshInFlight) {
  for (int k = 0; k < 5; ++k) {
    KfacOptimizer opt(kNet, net_config(true));
    Driver d;
    for (int u = 0; u < 5 + k; ++u) (void)d.update(opt);  // requests at 4 and 8
  }
}

// compute_threads 2 (statistics groups and the factored-damping solves on a helper thread) is
// bit-identical to 1, and accumulate_all_statistics to per-layer accumulate_statistics.
TEST(KfacThreads, TwoComputeThreadsAreBitIdenticalToOne) {
  KfacConfig one = net_config(false);
  one.compute_threads = 1;
  KfacConfig two = net_config(false);
  two.compute_threads = 2;
  KfacOptimizer per_layer(kNet, one);
  KfacOptimizer all_one(kNet, one);
  KfacOptimizer all_two(kNet, two);
  Driver dp;
  Driver d1;
  Driver d2;
  // Drivers share the seed: the same statistics and gradients for all three.
  for (int u = 0; u < 12; ++u) {
    for (Driver* d : {&dp, &d1, &d2}) {
      KfacOptimizer& opt = d == &dp ? per_layer : (d == &d1 ? all_one : all_two);
      const int n = 5;
      std::vector<RowMatrixXf> a;
      std::vector<RowMatrixXf> g;
      std::vector<ConstMatrixView> av;
      std::vector<ConstMatrixView> gv;
      for (const auto& s : kNet) {
        const auto rows = static_cast<Eigen::Index>(n) * s.spatial_locations;
        a.push_back(random_inputs(d->rng, rows, s.in_with_bias));
        g.push_back(random_rows(d->rng, rows, s.out, 0.3F));
      }
      for (std::size_t i = 0; i < kNet.size(); ++i) {
        av.emplace_back(a[i].data(), a[i].rows(), a[i].cols());
        gv.emplace_back(g[i].data(), g[i].rows(), g[i].cols());
      }
      if (d == &dp) {
        for (std::size_t i = 0; i < kNet.size(); ++i)
          ASSERT_TRUE(opt.accumulate_statistics(static_cast<int>(i), a[i], g[i], n));
      } else {
        ASSERT_EQ(opt.accumulate_all_statistics(av, gv, n), static_cast<int>(kNet.size()));
      }
      std::vector<RowMatrixXf> grads;
      std::vector<ConstMatrixView> gr;
      std::vector<MatrixView> w;
      for (const auto& s : kNet) grads.push_back(random_rows(d->rng, s.out, s.in_with_bias));
      for (std::size_t i = 0; i < kNet.size(); ++i) {
        gr.emplace_back(grads[i].data(), grads[i].rows(), grads[i].cols());
        w.emplace_back(d->weights[i].data(), d->weights[i].rows(), d->weights[i].cols());
      }
      (void)opt.step(gr, w);
    }
  }
  EXPECT_EQ(state_of(all_one), state_of(all_two));
  EXPECT_EQ(state_of(all_one), state_of(per_layer));
  for (std::size_t i = 0; i < kNet.size(); ++i) {
    EXPECT_EQ(d1.weights[i], d2.weights[i]);
    EXPECT_EQ(d1.weights[i], dp.weights[i]);
  }
  // Shape errors throw before any layer changes.
  const auto before = state_of(all_two);
  std::vector<RowMatrixXf> a{random_inputs(d1.rng, 45, 10), random_inputs(d1.rng, 5, 13), random_inputs(d1.rng, 4, 7)};
  std::vector<RowMatrixXf> g{random_rows(d1.rng, 45, 4), random_rows(d1.rng, 5, 6), random_rows(d1.rng, 4, 3)};
  std::vector<ConstMatrixView> av;
  std::vector<ConstMatrixView> gv;
  for (std::size_t i = 0; i < 3; ++i) {
    av.emplace_back(a[i].data(), a[i].rows(), a[i].cols());
    gv.emplace_back(g[i].data(), g[i].rows(), g[i].cols());
  }
  EXPECT_THROW((void)all_two.accumulate_all_statistics(av, gv, 5), Error);  // last layer has 4 rows
  EXPECT_EQ(state_of(all_two), before);
}

// stage_state parses without changing anything; commit_state installs exactly what load_state
// would.
TEST(KfacState, StageThenCommitEqualsLoad) {
  KfacOptimizer source(kNet, net_config(false));
  Driver d;
  for (int u = 0; u < 9; ++u) (void)d.update(source);
  const auto saved = state_of(source);
  KfacOptimizer target(kNet, net_config(false));
  const auto fresh = state_of(target);
  ByteReader in(saved, "kfac state");
  auto staged = target.stage_state(in);
  in.expect_end();
  EXPECT_EQ(state_of(target), fresh);
  target.commit_state(std::move(staged));
  EXPECT_EQ(state_of(target), saved);
}

// A version 4 state (before lazy decay: the factors themselves, no scale) still loads, with every
// scale 1 and the same factors; the run goes on from it.
TEST(KfacState, VersionFourStateLoadsWithUnitScales) {
  KfacOptimizer source(kNet, net_config(false));
  Driver d;
  for (int u = 0; u < 9; ++u) (void)d.update(source);
  const auto v5 = state_of(source);
  // Rewrite as version 4: drop each layer's f64 scale, multiply its A and G by it.
  std::vector<std::uint8_t> v4(v5.begin(), v5.begin() + 4 + 4 + 4 * 13 + 8 + 8);
  const std::uint32_t four = 4;
  std::memcpy(v4.data(), &four, sizeof four);
  std::size_t at = v4.size();
  for (std::size_t i = 0; i < kNet.size(); ++i) {
    ASSERT_LT(source.factors(static_cast<int>(i)).scale(), 1.0) << kNet[i].name;  // lazy decay in use
    v4.insert(v4.end(), v5.begin() + static_cast<std::ptrdiff_t>(at), v5.begin() + static_cast<std::ptrdiff_t>(at + 8));
    double scale = 0.0;
    std::memcpy(&scale, v5.data() + at + 8, sizeof scale);
    at += 16;
    const auto in = static_cast<std::size_t>(kNet[i].in_with_bias), out = static_cast<std::size_t>(kNet[i].out);
    for (std::size_t k = 0; k < in * in + out * out; ++k, at += 4) {
      float v = 0.0F;
      std::memcpy(&v, v5.data() + at, sizeof v);
      v = static_cast<float>(v * scale);
      v4.insert(v4.end(), reinterpret_cast<const std::uint8_t*>(&v), reinterpret_cast<const std::uint8_t*>(&v) + 4);
    }
    const std::size_t velocity = 4 * in * out;
    v4.insert(v4.end(), v5.begin() + static_cast<std::ptrdiff_t>(at),
              v5.begin() + static_cast<std::ptrdiff_t>(at + velocity));
    at += velocity;
  }
  v4.insert(v4.end(), v5.begin() + static_cast<std::ptrdiff_t>(at), v5.end());
  KfacOptimizer target(kNet, net_config(false));
  ByteReader in(v4, "kfac state v4");
  target.load_state(in);
  in.expect_end();
  for (std::size_t i = 0; i < kNet.size(); ++i) {
    const auto& want = source.factors(static_cast<int>(i));
    const auto& got = target.factors(static_cast<int>(i));
    EXPECT_EQ(got.scale(), 1.0);
    EXPECT_EQ(got.batches(), want.batches());
    EXPECT_LE((got.a() - want.a()).cwiseAbs().maxCoeff(), 1e-6F * want.a().cwiseAbs().maxCoeff()) << kNet[i].name;
    EXPECT_LE((got.g() - want.g()).cwiseAbs().maxCoeff(), 1e-6F * want.g().cwiseAbs().maxCoeff()) << kNet[i].name;
  }
  Driver d2 = d;
  EXPECT_EQ(d.update(source).kind, UpdateReport::Kind::kKfac);
  EXPECT_EQ(d2.update(target).kind, UpdateReport::Kind::kKfac);
  for (std::size_t i = 0; i < kNet.size(); ++i) {
    EXPECT_LE((d2.weights[i] - d.weights[i]).cwiseAbs().maxCoeff(), 1e-5F) << kNet[i].name;
  }
}

}  // namespace
}  // namespace xacktr::kfac
