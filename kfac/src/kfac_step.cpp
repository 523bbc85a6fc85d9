// KfacOptimizer's update (kfac_optimizer.h, step()): the cold momentum-SGD updates, and the K-FAC
// update: precondition, trust region, momentum, weights. The statistics, the refresh schedule and
// the state are kfac_optimizer.cpp's.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "two_way.h"
#include "xacktr/core/error.h"
#include "xacktr/core/log.h"
#include "xacktr/kfac/kfac_optimizer.h"

namespace xacktr::kfac {

UpdateReport KfacOptimizer::step(std::span<const ConstMatrixView> gradients, std::span<MatrixView> weights) {
  if (gradients.size() != layers_.size() || weights.size() != layers_.size()) {
    throw_invalid_argument("kfac step: expected " + std::to_string(layers_.size()) + " gradients and weights, got " +
                           std::to_string(gradients.size()) + " and " + std::to_string(weights.size()));
  }
  // Row-major callers (tests, tools): column-major copies, then the zero-copy path.
  std::vector<Eigen::MatrixXf> g(layers_.size());
  std::vector<Eigen::MatrixXf> w(layers_.size());
  std::vector<ColConstMatrixView> gv;
  std::vector<ColMatrixView> wv;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    g[i] = gradients[i];
    w[i] = weights[i];
    gv.emplace_back(g[i].data(), g[i].rows(), g[i].cols());
    wv.emplace_back(w[i].data(), w[i].rows(), w[i].cols());
  }
  UpdateReport report = step(std::span<const ColConstMatrixView>(gv), std::span<ColMatrixView>(wv));
  if (report.kind != UpdateReport::Kind::kSkipped) {
    for (std::size_t i = 0; i < layers_.size(); ++i) weights[i] = w[i];
  }
  return report;
}

namespace {

// Double accumulation in a fixed order that depends on n only (lane i % 8, lanes summed in a fixed
// tree), never on alignment or addresses; the 8 independent lanes let the compiler vectorize.
double dot(const float* px, const float* py, Eigen::Index n) {
  constexpr Eigen::Index kLanes = 8;
  double lane[kLanes] = {};
  const Eigen::Index blocked = n - n % kLanes;
  for (Eigen::Index i = 0; i < blocked; i += kLanes) {
    for (Eigen::Index k = 0; k < kLanes; ++k) {
      lane[k] += static_cast<double>(px[i + k]) * static_cast<double>(py[i + k]);
    }
  }
  for (Eigen::Index i = blocked; i < n; ++i)
    lane[i - blocked] += static_cast<double>(px[i]) * static_cast<double>(py[i]);
  return ((lane[0] + lane[4]) + (lane[2] + lane[6])) + ((lane[1] + lane[5]) + (lane[3] + lane[7]));
}

// Runs body(half, layer, first, count) over the elements of every layer (sizes[layer] each), split
// into two fixed halves per layer: half 0 = [0, n / 2), half 1 = the rest, the second on a helper
// thread when `parallel`.
template <typename Body>
void over_layer_halves(bool parallel, const std::vector<Eigen::Index>& sizes, Body&& body) {
  detail::run_two_way(
      parallel,
      [&] {
        for (std::size_t i = 0; i < sizes.size(); ++i) body(0, i, Eigen::Index{0}, sizes[i] / 2);
      },
      [&] {
        for (std::size_t i = 0; i < sizes.size(); ++i) body(1, i, sizes[i] / 2, sizes[i] - sizes[i] / 2);
      });
}

UpdateReport skipped(UpdateReport report, const std::string& reason) {
  report.kind = UpdateReport::Kind::kSkipped;
  report.skip_reason = reason;
  log_warn("kfac: update " + std::to_string(report.update_index) + " skipped: " + reason);
  return report;
}

}  // namespace

UpdateReport KfacOptimizer::step(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights) {
  check_step_shapes(gradients, weights);
  UpdateReport report;
  const std::int64_t u = update_count_;
  report.update_index = u;
  process_schedule(report);
  ++update_count_;
  const bool cold = u < config_.cold_iterations;
  report.learning_rate = learning_rate_at(u, cold);
  // K-FAC steps check the gradient inside their fused pass after preconditioning; the other two
  // paths check it here first.
  if (cold || !active_) {
    double squared = 0.0;
    for (std::size_t i = 0; i < layers_.size(); ++i) {
      const double layer_squared = dot(gradients[i].data(), gradients[i].data(), gradients[i].size());
      if (!std::isfinite(layer_squared))
        return skipped(report, "non-finite gradient in layer '" + layers_[i].name + "'");
      squared += layer_squared;
    }
    report.gradient_norm = std::sqrt(squared);
  }
  if (cold) return cold_step(gradients, weights, report);
  if (!active_) return skipped(report, "no valid preconditioner");
  return kfac_step(gradients, weights, report);
}

void KfacOptimizer::check_step_shapes(std::span<const ColConstMatrixView> gradients,
                                      std::span<ColMatrixView> weights) const {
  if (gradients.size() != layers_.size() || weights.size() != layers_.size()) {
    throw_invalid_argument("kfac step: expected " + std::to_string(layers_.size()) + " gradients and weights, got " +
                           std::to_string(gradients.size()) + " and " + std::to_string(weights.size()));
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    const LayerShape& s = layers_[i];
    if (gradients[i].rows() != s.out || gradients[i].cols() != s.in_with_bias || weights[i].rows() != s.out ||
        weights[i].cols() != s.in_with_bias) {
      throw_invalid_argument("kfac step: layer '" + s.name + "' gradient/weights must be " + std::to_string(s.out) +
                             "x" + std::to_string(s.in_with_bias));
    }
  }
}

// The learning rate of update u: linear decay when configured, the cold rate in the cold phase.
float KfacOptimizer::learning_rate_at(std::int64_t u, bool cold) const {
  float lr = config_.learning_rate;
  if (config_.lr_decay_updates > 0) {
    const double left = 1.0 - static_cast<double>(u) / static_cast<double>(config_.lr_decay_updates);
    lr = static_cast<float>(static_cast<double>(lr) * std::max(0.0, left));
  }
  if (cold) lr *= config_.effective_cold_learning_rate() / config_.learning_rate;
  return lr;
}

// Momentum SGD on the gradient clipped to cold_max_grad_norm (report.gradient_norm is set).
UpdateReport KfacOptimizer::cold_step(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights,
                                      UpdateReport report) {
  float scale = 1.0F;
  if (config_.cold_max_grad_norm > 0.0F && report.gradient_norm > config_.cold_max_grad_norm) {
    scale = static_cast<float>(config_.cold_max_grad_norm / report.gradient_norm);
  }
  report.step_scale = scale;
  const float m = config_.momentum;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    update_scratch_[i].noalias() = m * velocity_[i] + scale * gradients[i];
    if (!update_scratch_[i].allFinite()) return skipped(report, "non-finite update in layer '" + layers_[i].name + "'");
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    velocity_[i].swap(update_scratch_[i]);
    weights[i] -= report.learning_rate * velocity_[i];
  }
  report.kind = UpdateReport::Kind::kColdSgd;
  return report;
}

// The preconditioned gradients into update_scratch_. Exact-damping layers are applied serially in
// two fixed groups (one per thread); factored layers split their own work in two. Neither split
// depends on compute_threads.
void KfacOptimizer::precondition_into_scratch(std::span<const ColConstMatrixView> gradients, bool parallel) {
  auto apply_group = [&](int which) {
    for (std::size_t i = 0; i < layers_.size(); ++i) {
      if (apply_group_[i] == which) active_->layers[i].apply(gradients[i], update_scratch_[i], apply_scratch_[i]);
    }
  };
  detail::run_two_way(
      parallel, [&] { apply_group(0); }, [&] { apply_group(1); });
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    if (apply_group_[i] < 0) active_->layers[i].apply(gradients[i], update_scratch_[i], work_scratch_, parallel);
  }
}

// The gradient norm, the update's KL estimate vfv = lr^2 p.g and the trust-region scale
// min(1, sqrt(kl_clip / vfv)) into `report`; the reason to skip the update, if any.
template <typename HalfPasses>
std::optional<std::string> KfacOptimizer::trust_region(std::span<const ColConstMatrixView> gradients,
                                                       HalfPasses& half_passes, UpdateReport& report) const {
  const std::size_t n_layers = layers_.size();
  std::vector<double> gg(2 * n_layers, 0.0), pg(2 * n_layers, 0.0);
  half_passes([&](int half, std::size_t i, Eigen::Index first, Eigen::Index count) {
    const float* g = gradients[i].data() + first;
    const float* p = update_scratch_[i].data() + first;
    gg[2 * i + half] = dot(g, g, count);
    pg[2 * i + half] = dot(p, g, count);
  });
  double squared = 0.0, pg_sum = 0.0;
  for (std::size_t i = 0; i < n_layers; ++i) {
    const double layer_squared = gg[2 * i] + gg[2 * i + 1];
    if (!std::isfinite(layer_squared)) return "non-finite gradient in layer '" + layers_[i].name + "'";
    squared += layer_squared;
    pg_sum += pg[2 * i] + pg[2 * i + 1];
  }
  report.gradient_norm = std::sqrt(squared);
  const auto lr = static_cast<double>(report.learning_rate);
  report.vfv = lr * lr * pg_sum;
  if (!std::isfinite(report.vfv)) return "non-finite preconditioned update";
  report.step_scale =
      report.vfv > 0.0 ? static_cast<float>(std::min(1.0, std::sqrt(static_cast<double>(config_.kl_clip) / report.vfv)))
                       : 1.0F;
  return std::nullopt;
}

// A K-FAC update. After preconditioning, the rest is memory-bound passes over all parameters,
// each split into the two fixed halves of every layer (half_passes): g.g and p.g in one pass, then
// the new velocity with its finiteness check, then the weights. Sums combine the halves in a fixed
// order: results do not depend on compute_threads.
UpdateReport KfacOptimizer::kfac_step(std::span<const ColConstMatrixView> gradients, std::span<ColMatrixView> weights,
                                      UpdateReport report) {
  const bool parallel = config_.compute_threads >= 2;
  precondition_into_scratch(gradients, parallel);
  const std::size_t n_layers = layers_.size();
  std::vector<Eigen::Index> sizes(n_layers);
  for (std::size_t i = 0; i < n_layers; ++i) sizes[i] = velocity_[i].size();
  auto half_passes = [&](auto&& body) { over_layer_halves(parallel, sizes, body); };
  if (auto bad = trust_region(gradients, half_passes, report)) return skipped(report, *bad);
  // Baselines keeps the K-FAC momentum apart from the cold one: it starts from zero.
  const float m_eff = kfac_steps_ == 0 ? 0.0F : config_.momentum;
  const float scale = report.step_scale;
  std::vector<char> finite(2 * n_layers, 1);
  half_passes([&](int half, std::size_t i, Eigen::Index first, Eigen::Index count) {
    const float* v = velocity_[i].data() + first;
    float* u = update_scratch_[i].data() + first;
    bool ok = true;
    for (Eigen::Index k = 0; k < count; ++k) {
      u[k] = m_eff * v[k] + scale * u[k];
      ok &= std::isfinite(u[k]);
    }
    finite[2 * i + half] = ok ? 1 : 0;
  });
  for (std::size_t i = 0; i < n_layers; ++i) {
    if (finite[2 * i] == 0 || finite[2 * i + 1] == 0) {
      return skipped(report, "non-finite update in layer '" + layers_[i].name + "'");
    }
  }
  const float step_size = report.learning_rate * (1.0F - config_.momentum);
  for (std::size_t i = 0; i < n_layers; ++i) velocity_[i].swap(update_scratch_[i]);
  half_passes([&](int, std::size_t i, Eigen::Index first, Eigen::Index count) {
    const float* v = velocity_[i].data() + first;
    float* w = weights[i].data() + first;
    for (Eigen::Index k = 0; k < count; ++k) w[k] -= step_size * v[k];
  });
  ++kfac_steps_;
  report.kind = UpdateReport::Kind::kKfac;
  return report;
}

}  // namespace xacktr::kfac
