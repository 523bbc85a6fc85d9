// kfac_bench --layers: the optimizer alone with random data, per layer of the paper net:
// statistics, refresh with exact (eigen) vs factored (Cholesky) vs low-rank factored damping,
// preconditioning; thread CPU seconds (median of --repeats).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_timing.h"
#include "xacktr/core/rng.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/nn/architecture.h"
#include "xacktr/nn/network.h"

using xacktr::Rng;
using namespace xacktr::kfac;
using xacktr::bench::median_thread_seconds;

namespace {

// ReLU features of a low-rank Gaussian mixture: correlated, non-negative inputs with a decaying
// spectrum, like conv activations (plain i.i.d. noise would give A close to a multiple of I).
RowMatrixXf feature_rows(Rng& rng, Eigen::Index rows, Eigen::Index in_with_bias) {
  const Eigen::Index rank = 32;
  RowMatrixXf mix(rank, in_with_bias - 1), z(rows, rank);
  for (Eigen::Index i = 0; i < mix.size(); ++i) mix.data()[i] = rng.uniform_float() - 0.5F;
  for (Eigen::Index i = 0; i < z.size(); ++i) z.data()[i] = rng.uniform_float() - 0.5F;
  RowMatrixXf a(rows, in_with_bias);
  a.leftCols(in_with_bias - 1) = (z * mix).cwiseMax(0.0F);
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j + 1 < in_with_bias; ++j) a(i, j) += 0.05F * rng.uniform_float();
  }
  a.col(in_with_bias - 1).setOnes();
  return a;
}

RowMatrixXf noise_rows(Rng& rng, Eigen::Index rows, Eigen::Index cols, float scale) {
  RowMatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = scale * (rng.uniform_float() - 0.5F);
  return m;
}

}  // namespace

int run_layers(int batch, int repeats, int interval, bool eigen_fc, const KfacConfig& base) {
  const int actions = 18;
  const std::vector<LayerShape> layers = {
      {LayerKind::kConv, 8 * 8 * 4 + 1, 32, 20 * 20, "conv1"},
      {LayerKind::kConv, 4 * 4 * 32 + 1, 64, 9 * 9, "conv2"},
      {LayerKind::kConv, 3 * 3 * 64 + 1, 64, 7 * 7, "conv3"},
      {LayerKind::kFullyConnected, 7 * 7 * 64 + 1, 512, 1, "fc"},
      {LayerKind::kFullyConnected, 512 + 1, actions, 1, "policy"},
      {LayerKind::kFullyConnected, 512 + 1, 1, 1, "value"},
  };
  KfacConfig config = base;  // refreshes timed separately below
  config.background_refresh = false;
  config.compute_threads = 1;  // thread CPU time below then covers all the work
  config.cold_iterations = 0;
  config.refresh_lag_updates = 0;
  config.refresh_interval_updates = 1 << 30;  // only the initial refresh inside step()
  KfacOptimizer opt(layers, config);

  Rng rng(7);
  std::printf("kfac_bench: batch %d, %d repeats (median), refresh interval %d, Eigen %d.%d.%d, SIMD %s\n", batch,
              repeats, interval, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION,
              Eigen::SimdInstructionSetsInUse());
  std::vector<RowMatrixXf> a_rows, g_rows, grads, weights;
  std::size_t params = 0;
  const int stats_batch = statistics_sample_count(batch, config);
  std::printf("statistics on %d of %d examples (stats_sample_fraction %.4g), conv A every %d-th location row\n",
              stats_batch, batch, static_cast<double>(config.stats_sample_fraction), config.stats_conv_location_stride);
  for (const auto& s : layers) {
    const Eigen::Index rows = static_cast<Eigen::Index>(stats_batch) * s.spatial_locations;
    a_rows.push_back(feature_rows(rng, rows, s.in_with_bias));
    g_rows.push_back(noise_rows(rng, rows, s.out, 0.1F));
    grads.push_back(noise_rows(rng, s.out, s.in_with_bias, 0.01F));
    weights.push_back(noise_rows(rng, s.out, s.in_with_bias, 0.1F));
    params += static_cast<std::size_t>(s.out) * static_cast<std::size_t>(s.in_with_bias);
  }
  std::printf("%zu parameters\n\n", params);

  std::printf("%-7s %6s %5s %7s | %9s | %10s %10s %10s | %10s %10s %10s\n", "layer", "A dim", "G dim", "rows",
              "stats s", "eig ref s", "chol ref s", "lowr ref s", "eig app s", "chol app s", "lowr app s");
  double stats_total = 0.0, eig_ref_total = 0.0, chol_ref_total = 0.0;
  std::vector<double> eig_apply(layers.size()), chol_apply(layers.size());
  std::vector<double> eig_refresh(layers.size()), chol_refresh(layers.size());
  std::vector<double> lowr_refresh(layers.size(), NAN), lowr_apply(layers.size(), NAN);
  double fc_rel = 0.0, fc_cos = 0.0;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const auto& s = layers[i];
    const double stats = median_thread_seconds(repeats, [&] {
      if (!opt.accumulate_statistics(static_cast<int>(i), a_rows[i], g_rows[i], stats_batch)) std::abort();
    });
    stats_total += stats;
    const Eigen::MatrixXf fa = opt.factors(static_cast<int>(i)).a(), fg = opt.factors(static_cast<int>(i)).g();
    LayerPreconditioner eig, chol, lowr;
    std::string failure;
    const bool big = s.in_with_bias > 1024;
    double eig_ref = NAN;
    if (eigen_fc || !big) {
      eig_ref = median_thread_seconds(big ? 1 : repeats, [&] {
        if (!eig.compute(InverseMethod::kEigenExactDamping, fa, fg, config.damping, &failure)) std::abort();
      });
    }
    const double chol_ref = median_thread_seconds(repeats, [&] {
      if (!chol.compute(InverseMethod::kCholeskyFactoredDamping, fa, fg, config.damping, &failure)) std::abort();
    });
    const bool low_rank_ok =
        config.low_rank_a_rank > 0 && config.low_rank_a_rank + config.low_rank_oversampling < s.in_with_bias;
    if (low_rank_ok) {
      lowr_refresh[i] = median_thread_seconds(big ? 1 : repeats, [&] {
        if (!lowr.compute(InverseMethod::kLowRankFactoredDamping, fa, fg, config.damping, &failure,
                          config.low_rank_options()))
          std::abort();
      });
    }
    Eigen::MatrixXf out, work, out2;
    const Eigen::MatrixXf grad = grads[i];
    if (!std::isnan(eig_ref)) eig_apply[i] = median_thread_seconds(repeats, [&] { eig.apply(grad, out, work); });
    chol_apply[i] = median_thread_seconds(repeats, [&] { chol.apply(grad, out2, work); });
    if (low_rank_ok) {
      Eigen::MatrixXf out3;
      lowr_apply[i] = median_thread_seconds(repeats, [&] { lowr.apply(grad, out3, work); });
    }
    if (big && !std::isnan(eig_ref)) {
      fc_rel = (out2 - out).norm() / out.norm();
      fc_cos = static_cast<double>(out2.cwiseProduct(out).sum()) / (static_cast<double>(out2.norm()) * out.norm());
    }
    eig_refresh[i] = eig_ref;
    chol_refresh[i] = chol_ref;
    const InverseMethod chosen = opt.inverse_method(static_cast<int>(i));
    const char* chosen_name = "eigen";
    if (chosen == InverseMethod::kEigenExactDamping) {
      eig_ref_total += eig_ref;
    } else if (chosen == InverseMethod::kCholeskyFactoredDamping) {
      chol_ref_total += chol_ref;
      chosen_name = "cholesky";
    } else {
      chol_ref_total += lowr_refresh[i];
      chosen_name = "low-rank";
    }
    std::printf("%-7s %6d %5d %7lld | %9.4f | %10.4f %10.4f %10.4f | %10.4f %10.4f %10.4f  (default: %s)\n",
                s.name.c_str(), s.in_with_bias, s.out, static_cast<long long>(a_rows[i].rows()), stats, eig_ref,
                chol_ref, lowr_refresh[i], eig_apply[i], chol_apply[i], lowr_apply[i], chosen_name);
  }
  const double refresh_default = eig_ref_total + chol_ref_total;

  std::vector<ConstMatrixView> g;
  std::vector<MatrixView> w;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    g.emplace_back(grads[i].data(), grads[i].rows(), grads[i].cols());
    w.emplace_back(weights[i].data(), weights[i].rows(), weights[i].cols());
  }
  (void)opt.step(g, w);  // installs the initial preconditioner (not timed)
  const double step = median_thread_seconds(repeats, [&] {
    if (opt.step(g, w).kind != UpdateReport::Kind::kKfac) std::abort();
  });

  std::vector<RowMatrixXf> velocity;
  velocity.reserve(layers.size());
  for (const auto& s : layers) velocity.push_back(RowMatrixXf::Zero(s.out, s.in_with_bias));
  const double sgd = median_thread_seconds(std::max(repeats, 5), [&] {
    for (std::size_t i = 0; i < layers.size(); ++i) {
      velocity[i] = 0.9F * velocity[i] + grads[i];
      weights[i] -= 0.125F * velocity[i];
    }
  });

  const double amortized = refresh_default / interval;
  const double total = stats_total + amortized + step;
  std::printf("\nphase (default config: eigen_max_dim %d)        seconds   x SGD update\n", config.eigen_max_dim);
  std::printf("statistics accumulation, all layers        %9.4f   %9.0f\n", stats_total, stats_total / sgd);
  std::printf("refresh, all layers (once)                 %9.4f   %9.0f\n", refresh_default, refresh_default / sgd);
  std::printf("refresh amortized over %2d updates          %9.4f   %9.0f\n", interval, amortized, amortized / sgd);
  std::printf("step: precondition + KL clip + momentum    %9.4f   %9.0f\n", step, step / sgd);
  std::printf("full K-FAC update                          %9.4f   %9.0f\n", total, total / sgd);
  std::printf("plain momentum-SGD update                  %9.6f   %9.0f\n", sgd, 1.0);
  if (eigen_fc && opt.inverse_method(3) == InverseMethod::kCholeskyFactoredDamping) {
    const std::size_t fc = 3;
    std::printf(
        "\nfc layer with exact damping instead (eigen_max_dim >= 3137): refresh %.3f s instead of %.3f s, "
        "apply %.4f s instead of %.4f s per update\n",
        eig_refresh[fc], chol_refresh[fc], eig_apply[fc], chol_apply[fc]);
    const double all_eigen_total = stats_total + (refresh_default - chol_refresh[fc] + eig_refresh[fc]) / interval +
                                   step - chol_apply[fc] + eig_apply[fc];
    std::printf("full K-FAC update with exact damping everywhere (estimated from the parts): %.4f s = %.0f x SGD\n",
                all_eigen_total, all_eigen_total / sgd);
    std::printf("fc layer factored vs exact damped update on this data: relative difference %.3f, cosine %.4f\n",
                fc_rel, fc_cos);
  }
  return 0;
}
