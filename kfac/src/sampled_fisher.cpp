#include "xacktr/kfac/sampled_fisher.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "xacktr/core/error.h"
#include "xacktr/kfac/config.h"

namespace xacktr::kfac {

void sample_fisher_output_gradients(std::span<const float> logits, std::span<const float> values, int num_actions,
                                    const SampledFisherConfig& config, Rng& rng, std::span<float> d_logits,
                                    std::span<float> d_values) {
  if (num_actions < 1) throw_invalid_argument("sampled fisher: num_actions must be >= 1");
  const std::size_t a = static_cast<std::size_t>(num_actions);
  const std::size_t batch = values.size();
  if (logits.size() != batch * a || d_logits.size() != logits.size() || d_values.size() != batch) {
    throw_invalid_argument("sampled fisher: sizes disagree (logits " + std::to_string(logits.size()) + ", values " +
                           std::to_string(batch) + ", actions " + std::to_string(num_actions) + ", d_logits " +
                           std::to_string(d_logits.size()) + ", d_values " + std::to_string(d_values.size()) + ")");
  }
  std::vector<double> p(a);
  for (std::size_t i = 0; i < batch; ++i) {
    const float* row = logits.data() + i * a;
    const float top = *std::max_element(row, row + a);
    double sum = 0.0;
    for (std::size_t k = 0; k < a; ++k) {
      p[k] = std::exp(static_cast<double>(row[k]) - static_cast<double>(top));
      sum += p[k];
    }
    for (std::size_t k = 0; k < a; ++k) p[k] /= sum;
    const double u = rng.uniform_double();
    std::size_t action = a - 1;
    double cumulative = 0.0;
    for (std::size_t k = 0; k < a; ++k) {
      cumulative += p[k];
      if (u < cumulative) {
        action = k;
        break;
      }
    }
    float* out = d_logits.data() + i * a;
    for (std::size_t k = 0; k < a; ++k) out[k] = static_cast<float>((k == action ? 1.0 : 0.0) - p[k]);
    d_values[i] = static_cast<float>(2.0 * static_cast<double>(config.value_fisher_coef) * rng.normal());
  }
}

void choose_statistics_samples(int batch, int count, Rng& rng, std::vector<std::uint32_t>& out) {
  if (batch < 1) throw_invalid_argument("statistics samples: batch must be >= 1");
  if (count < 1 || count > batch) {
    throw_invalid_argument("statistics samples: count must be in [1, " + std::to_string(batch) + "], got " +
                           std::to_string(count));
  }
  const auto n = static_cast<std::size_t>(batch);
  const auto picked = static_cast<std::size_t>(count);
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint32_t>(i);
  if (picked == n) return;
  for (std::size_t i = 0; i < picked; ++i) {
    const auto j = i + static_cast<std::size_t>(rng.uniform_below(n - i));
    std::swap(out[i], out[j]);
  }
  out.resize(picked);
  std::sort(out.begin(), out.end());
}

}  // namespace xacktr::kfac
