#include "first_order_optimizers.h"

#include <cmath>
#include <string>
#include <vector>

#include "xacktr/core/error.h"

namespace xacktr::runtime {
namespace {

// The shared part: the update counter, one state value per parameter, the global-norm clip, the
// skip on a non-finite gradient and the checkpoint state (counter, count, values).
class FirstOrderOptimizer : public Optimizer {
 public:
  FirstOrderOptimizer(float max_grad_norm, std::size_t param_count, float initial_state)
      : max_grad_norm_(max_grad_norm), state_(param_count, initial_state) {}

  RolloutObservation observe_rollout(nn::Network& /*network*/, nn::Workspace& /*ws*/,
                                     const Rollout& /*rollout*/) override {
    return {};
  }

  StepReport step(nn::Network& network, std::span<const float> grads) final {
    const std::span<float> w = network.params();
    if (grads.size() != w.size() || w.size() != state_.size()) {
      throw_invalid_argument("optimizer: gradient of " + std::to_string(grads.size()) + " values for " +
                             std::to_string(w.size()) + " parameters (state for " + std::to_string(state_.size()) +
                             ")");
    }
    StepReport report{.update_index = updates_++, .learning_rate = learning_rate()};
    double sum = 0.0;
    for (const float g : grads) sum += static_cast<double>(g) * g;
    report.gradient_norm = std::sqrt(sum);
    if (!std::isfinite(report.gradient_norm)) {
      report.skip_reason = "non-finite gradient";
      return report;  // kSkipped: parameters and state unchanged
    }
    if (max_grad_norm_ > 0.0F && report.gradient_norm > max_grad_norm_) {
      report.step_scale = static_cast<float>(max_grad_norm_ / report.gradient_norm);
    }
    apply(w, grads, report.step_scale, state_);
    report.kind = StepReport::Kind::kFirstOrder;
    return report;
  }

  void save_state(ByteWriter& out) const override {
    out.put(updates_);
    out.put(static_cast<std::uint64_t>(state_.size()));
    out.put_array(std::span<const float>(state_));
  }

  std::function<void()> stage_state(ByteReader& in) override {
    // Bounded well below the type's maximum: step() counts on from it (found by fuzz_optimizer_state).
    constexpr std::int64_t kMaxUpdates = std::int64_t{1} << 62U;
    const auto updates = in.get_in_range<std::int64_t>(0, kMaxUpdates, "update count");
    const auto n = in.get_in_range<std::uint64_t>(state_.size(), state_.size(), "optimizer state size");
    auto values = std::make_shared<std::vector<float>>(n);
    in.get_array(std::span(*values), "optimizer state");
    for (const float v : *values) {
      if (!std::isfinite(v)) in.fail("non-finite optimizer state");
      if (!state_value_allowed(v)) in.fail(std::string("optimizer state value ") + std::to_string(v) + " " + rule());
    }
    return [this, updates, values] {
      updates_ = updates;
      state_ = std::move(*values);
    };
  }

 protected:
  [[nodiscard]] virtual float learning_rate() const noexcept = 0;
  // Whether a (finite) state value can be this optimizer's, and what the rule is (for messages).
  [[nodiscard]] virtual bool state_value_allowed(float /*v*/) const noexcept { return true; }
  [[nodiscard]] virtual const char* rule() const noexcept { return ""; }
  // w -= the step for gradient scale * g; `state` is the per-parameter state, updated in place.
  virtual void apply(std::span<float> w, std::span<const float> g, float scale, std::vector<float>& state) const = 0;

 private:
  float max_grad_norm_;
  std::int64_t updates_ = 0;
  std::vector<float> state_;
};

// v <- m v + s g, w <- w - lr v; the state is v (starting at 0).
class SgdOptimizer final : public FirstOrderOptimizer {
 public:
  SgdOptimizer(const SgdConfig& c, std::size_t n) : FirstOrderOptimizer(c.max_grad_norm, n, 0.0F), config_(c) {}
  [[nodiscard]] OptimizerKind kind() const noexcept override { return OptimizerKind::kSgd; }

 protected:
  [[nodiscard]] float learning_rate() const noexcept override { return config_.learning_rate; }
  void apply(std::span<float> w, std::span<const float> g, float scale, std::vector<float>& v) const override {
    const float m = config_.momentum;
    const float lr = config_.learning_rate;
    for (std::size_t i = 0; i < w.size(); ++i) {
      v[i] = m * v[i] + scale * g[i];
      w[i] -= lr * v[i];
    }
  }

 private:
  SgdConfig config_;
};

// TensorFlow's RMSProp without momentum, as Baselines' A2C uses it: ms <- a ms + (1 - a) (s g)^2
// with ms starting at 1, w <- w - lr s g / sqrt(ms + eps) (epsilon inside the root).
class RmspropOptimizer final : public FirstOrderOptimizer {
 public:
  RmspropOptimizer(const RmspropConfig& c, std::size_t n) : FirstOrderOptimizer(c.max_grad_norm, n, 1.0F), config_(c) {}
  [[nodiscard]] OptimizerKind kind() const noexcept override { return OptimizerKind::kRmsprop; }

 protected:
  [[nodiscard]] float learning_rate() const noexcept override { return config_.learning_rate; }
  // A mean square below 0 would take the root of a negative number: NaN parameters.
  [[nodiscard]] bool state_value_allowed(float v) const noexcept override { return v >= 0.0F; }
  [[nodiscard]] const char* rule() const noexcept override { return "is negative: a mean square is >= 0"; }
  void apply(std::span<float> w, std::span<const float> g, float scale, std::vector<float>& ms) const override {
    const float a = config_.alpha;
    const float lr = config_.learning_rate;
    const float eps = config_.epsilon;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const float gi = scale * g[i];
      ms[i] = a * ms[i] + (1.0F - a) * gi * gi;
      w[i] -= lr * gi / std::sqrt(ms[i] + eps);
    }
  }

 private:
  RmspropConfig config_;
};

}  // namespace

std::unique_ptr<Optimizer> make_sgd_optimizer(const SgdConfig& config, std::size_t param_count) {
  return std::make_unique<SgdOptimizer>(config, param_count);
}

std::unique_ptr<Optimizer> make_rmsprop_optimizer(const RmspropConfig& config, std::size_t param_count) {
  return std::make_unique<RmspropOptimizer>(config, param_count);
}

}  // namespace xacktr::runtime
