#include "xacktr/kfac/config.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "xacktr/core/error.h"

namespace xacktr::kfac {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw_invalid_argument("kfac config: " + what);
}

bool finite_positive(float v) { return std::isfinite(v) && v > 0.0F; }

}  // namespace

void KfacConfig::validate() const {
  require(finite_positive(learning_rate), "learning_rate must be finite and > 0, got " + std::to_string(learning_rate));
  require(std::isfinite(momentum) && momentum >= 0.0F && momentum < 1.0F,
          "momentum must be in [0, 1), got " + std::to_string(momentum));
  require(finite_positive(kl_clip), "kl_clip must be finite and > 0, got " + std::to_string(kl_clip));
  require(finite_positive(damping), "damping must be finite and > 0, got " + std::to_string(damping));
  require(std::isfinite(stats_decay) && stats_decay >= 0.0F && stats_decay < 1.0F,
          "stats_decay must be in [0, 1), got " + std::to_string(stats_decay));
  require(cold_iterations >= 0, "cold_iterations must be >= 0, got " + std::to_string(cold_iterations));
  require(!cold_learning_rate || finite_positive(*cold_learning_rate), "cold_learning_rate must be finite and > 0");
  require(std::isfinite(cold_max_grad_norm), "cold_max_grad_norm must be finite");
  require(refresh_interval_updates >= 1,
          "refresh_interval_updates must be >= 1, got " + std::to_string(refresh_interval_updates));
  require(refresh_lag_updates >= 0 && refresh_lag_updates <= refresh_interval_updates,
          "refresh_lag_updates must be in [0, refresh_interval_updates], got " + std::to_string(refresh_lag_updates));
  require(eigen_max_dim >= 0, "eigen_max_dim must be >= 0, got " + std::to_string(eigen_max_dim));
  require(refresh_thread_nice >= 0 && refresh_thread_nice <= 19,
          "refresh_thread_nice must be in [0, 19], got " + std::to_string(refresh_thread_nice));
  require(low_rank_a_rank >= 0, "low_rank_a_rank must be >= 0, got " + std::to_string(low_rank_a_rank));
  require(low_rank_oversampling >= 0,
          "low_rank_oversampling must be >= 0, got " + std::to_string(low_rank_oversampling));
  require(low_rank_power_iterations >= 0 && low_rank_power_iterations <= 20,
          "low_rank_power_iterations must be in [0, 20], got " + std::to_string(low_rank_power_iterations));
  require(std::isfinite(stats_sample_fraction) && stats_sample_fraction > 0.0F && stats_sample_fraction <= 1.0F,
          "stats_sample_fraction must be in (0, 1], got " + std::to_string(stats_sample_fraction));
  require(stats_conv_location_stride >= 1,
          "stats_conv_location_stride must be >= 1, got " + std::to_string(stats_conv_location_stride));
  require(std::isfinite(low_rank_g_tolerance) && low_rank_g_tolerance >= 0.0F && low_rank_g_tolerance < 1.0F,
          "low_rank_g_tolerance must be in [0, 1), got " + std::to_string(low_rank_g_tolerance));
  require(stats_min_samples >= 1, "stats_min_samples must be >= 1, got " + std::to_string(stats_min_samples));
  require(stats_conv_max_locations >= 1,
          "stats_conv_max_locations must be >= 1, got " + std::to_string(stats_conv_max_locations));
  require(stats_interval_updates >= 1,
          "stats_interval_updates must be >= 1, got " + std::to_string(stats_interval_updates));
  require(compute_threads >= 1 && compute_threads <= 2,
          "compute_threads must be 1 or 2, got " + std::to_string(compute_threads));
  require(lr_decay_updates >= 0, "lr_decay_updates must be >= 0, got " + std::to_string(lr_decay_updates));
}

int statistics_sample_count(int batch, float fraction, int min_samples) {
  if (batch < 1) return 0;
  const auto n = static_cast<int>(std::lround(static_cast<double>(fraction) * static_cast<double>(batch)));
  return std::clamp(n, std::clamp(min_samples, 1, batch), batch);
}

int statistics_sample_count(int batch, const KfacConfig& config) {
  return statistics_sample_count(batch, config.stats_sample_fraction, config.stats_min_samples);
}

int statistics_location_stride(const LayerShape& shape, const KfacConfig& config) {
  if (shape.kind != LayerKind::kConv) return 1;
  const int cap = std::max(1, config.stats_conv_max_locations);
  return std::max(config.stats_conv_location_stride, (shape.spatial_locations + cap - 1) / cap);
}

void validate_layer_shape(const LayerShape& shape) {
  const std::string name = "kfac layer '" + shape.name + "': ";
  if (shape.in_with_bias < 2) throw_invalid_argument(name + "in_with_bias must be >= 2 (inputs + bias)");
  if (shape.out < 1) throw_invalid_argument(name + "out must be >= 1");
  if (shape.spatial_locations < 1) throw_invalid_argument(name + "spatial_locations must be >= 1");
  if (shape.kind == LayerKind::kFullyConnected && shape.spatial_locations != 1) {
    throw_invalid_argument(name + "a fully connected layer has spatial_locations 1");
  }
  if (shape.kind != LayerKind::kFullyConnected && shape.kind != LayerKind::kConv) {
    throw_invalid_argument(name + "unknown layer kind");
  }
}

InverseMethod select_inverse_method(const LayerShape& shape, const KfacConfig& config) {
  if (std::max(shape.in_with_bias, shape.out) <= config.eigen_max_dim) return InverseMethod::kEigenExactDamping;
  const bool low_rank =
      config.low_rank_a_rank > 0 && static_cast<std::int64_t>(config.low_rank_a_rank) + config.low_rank_oversampling <
                                        static_cast<std::int64_t>(shape.in_with_bias);
  return low_rank ? InverseMethod::kLowRankFactoredDamping : InverseMethod::kCholeskyFactoredDamping;
}

}  // namespace xacktr::kfac
