// Output gradients for the sampled-Fisher backward pass of ACKTR (as OpenAI Baselines does it):
// the network runs a separate backward with these as the gradients of its outputs, and the
// per-layer pre-activation gradients of that pass are the G-side rows of the K-FAC statistics.
// Only live-rollout samples go through this; expert samples never do.
//
// Per example i (in order; the Rng is consumed in exactly this order, so results are
// reproducible):
//   policy: a_i ~ softmax(logits_i) drawn with one rng.uniform_double(); the gradient of
//           log pi(a_i | s_i) w.r.t. the logits is onehot(a_i) - softmax(logits_i).
//   value:  xi_i = rng.normal(); the gradient of Baselines' vf_fisher_loss
//           -coef (V - stop_gradient(V + xi))^2 w.r.t. V is 2 coef xi_i.
// Both are per-example (not divided by the batch size), as KroneckerFactors expects.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "xacktr/core/rng.h"

namespace xacktr::kfac {

struct SampledFisherConfig {
  // Weight of the value-function Fisher term (Baselines: vf_fisher_coef = 1.0).
  float value_fisher_coef = 1.0F;
};

// logits: batch x num_actions row-major; values: batch. d_logits / d_values receive the output
// gradients (same shapes). Throws kInvalidArgument on size mismatches or num_actions < 1.
// Non-finite logits give non-finite rows, which accumulate_statistics rejects.
void sample_fisher_output_gradients(std::span<const float> logits, std::span<const float> values, int num_actions,
                                    const SampledFisherConfig& config, Rng& rng, std::span<float> d_logits,
                                    std::span<float> d_values);

// The rollout samples whose sampled-Fisher statistics are accumulated this update: `count`
// (statistics_sample_count(batch, config)) distinct indices in [0, batch), a uniform subset
// without replacement (the first entries of a partial Fisher-Yates shuffle, one
// rng.uniform_below per picked sample), sorted ascending. With count == batch it is 0..batch-1
// and the Rng is not used. Throws kInvalidArgument unless 1 <= count <= batch.
void choose_statistics_samples(int batch, int count, Rng& rng, std::vector<std::uint32_t>& out);

}  // namespace xacktr::kfac
