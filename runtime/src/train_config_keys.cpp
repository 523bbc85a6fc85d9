#include "train_config_keys.h"

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include "xacktr/core/error.h"

namespace xacktr::runtime::detail {
namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A field's allowed values: [lo, hi], either end open (excluded) or infinite (unbounded).
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;
  [[nodiscard]] bool holds(double v) const { return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
};

std::string number_text(double v) {
  json j = v;
  if (std::floor(v) == v && std::abs(v) < 1e15) j = static_cast<long long>(v);
  return j.dump();
}

// "1..4096", ">= 0", "> 0", "in [0, 1)": the words validate() has always used.
std::string range_text(const Range& r, bool integer) {
  if (r.hi == kInf) return (r.lo_open ? "> " : ">= ") + number_text(r.lo);
  if (integer) return number_text(r.lo) + ".." + number_text(r.hi);
  return std::string("in ") + (r.lo_open ? "(" : "[") + number_text(r.lo) + ", " + number_text(r.hi) +
         (r.hi_open ? ")" : "]");
}

// Checked conversions of a JSON value: the right JSON type and in range of the field's type
// (nlohmann's get<int> wraps 4294967312 to 16 and truncates 16.5 to 16).
template <typename Int>
Int get_integer(const json& v) {
  if (!v.is_number_integer()) throw_invalid_argument("must be an integer, got " + v.dump());
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<Int>::max())) {
      throw_invalid_argument("out of range, got " + v.dump());
    }
    return static_cast<Int>(u);
  }
  const auto i = v.get<std::int64_t>();
  if (std::is_unsigned_v<Int> && i < 0) throw_invalid_argument("must not be negative, got " + v.dump());
  if (i < static_cast<std::int64_t>(std::numeric_limits<Int>::min()) ||
      (!std::is_unsigned_v<Int> && i > static_cast<std::int64_t>(std::numeric_limits<Int>::max()))) {
    throw_invalid_argument("out of range, got " + v.dump());
  }
  return static_cast<Int>(i);
}

template <typename Real>
Real get_real(const json& v) {
  if (!v.is_number()) throw_invalid_argument("must be a number, got " + v.dump());
  const auto d = v.get<double>();
  if (!std::isfinite(d) || std::abs(d) > static_cast<double>(std::numeric_limits<Real>::max())) {
    throw_invalid_argument("out of range, got " + v.dump());
  }
  return static_cast<Real>(d);
}

// The field a key names: `Get` is a lambda TrainConfig& -> field&.
template <typename Get>
using FieldOf = std::remove_reference_t<std::invoke_result_t<Get, TrainConfig&>>;

template <typename Get>
auto& field(Get get, const TrainConfig& c) {
  return get(const_cast<TrainConfig&>(c));  // NOLINT(cppcoreguidelines-pro-type-const-cast): read only
}

// A number key (integer or real, by the field's type), with an optional range.
template <typename Get>
ConfigKey number(std::string path, Get get, Range range = {}) {
  using T = FieldOf<Get>;
  constexpr bool kInteger = std::is_integral_v<T>;
  auto check = [path, get, range](const TrainConfig& c) {
    if (!range.holds(static_cast<double>(field(get, c)))) {
      throw_invalid_argument(path + " must be " + range_text(range, kInteger));
    }
  };
  auto read = [get](TrainConfig& c, const json& v) {  // the range is validate()'s, after every key
    if constexpr (kInteger) {
      get(c) = get_integer<T>(v);
    } else {
      get(c) = get_real<T>(v);
    }
  };
  return {std::move(path), read, [get](const TrainConfig& c) { return json(field(get, c)); }, check};
}

// A boolean or text key, with no range.
template <typename Get>
ConfigKey plain(std::string path, Get get) {
  using T = FieldOf<Get>;
  auto read = [get](TrainConfig& c, const json& v) {
    if constexpr (std::is_same_v<T, bool>) {
      if (!v.is_boolean()) throw_invalid_argument("must be true or false, got " + v.dump());
      get(c) = v.get<bool>();
    } else {
      if (!v.is_string()) throw_invalid_argument("must be a string, got " + v.dump());
      get(c) = v.get<std::string>();
    }
  };
  auto write = [get](const TrainConfig& c) {
    if constexpr (std::is_same_v<T, std::filesystem::path>) {
      return json(field(get, c).string());
    } else {
      return json(field(get, c));
    }
  };
  return {std::move(path), read, write, {}};
}

// A thread count: an integer 0..256, or "auto" (kAutoThreads).
template <typename Get>
ConfigKey threads(std::string path, Get get) {
  auto read = [get](TrainConfig& c, const json& v) {
    if (v.is_string() && v.get<std::string>() == "auto") {
      get(c) = kAutoThreads;
    } else if (v.is_number_integer()) {
      get(c) = get_integer<int>(v);
    } else {
      throw_invalid_argument("must be an integer or \"auto\", got " + v.dump());
    }
  };
  auto write = [get](const TrainConfig& c) {
    const int n = field(get, c);
    return n == kAutoThreads ? json("auto") : json(n);
  };
  auto check = [path, get](const TrainConfig& c) {
    const int n = field(get, c);
    if (n != kAutoThreads && (n < 0 || n > 256)) throw_invalid_argument(path + " must be 0..256 or \"auto\"");
  };
  return {std::move(path), read, write, check};
}

// A name key (an enum), through its parse and to_string functions.
template <typename Get, typename Parse, typename Name>
ConfigKey named(std::string path, Get get, Parse parse, Name name) {
  auto read = [get, parse](TrainConfig& c, const json& v) {
    if (!v.is_string()) throw_invalid_argument("must be a string, got " + v.dump());
    get(c) = parse(v.get<std::string>());
  };
  return {
      std::move(path), read, [get, name](const TrainConfig& c) { return json(std::string(name(field(get, c)))); }, {}};
}

const char* mode_name(TrainMode m) noexcept { return m == TrainMode::kPipelined ? "pipelined" : "synchronous"; }

TrainMode parse_mode(const std::string& text) {
  if (text == "synchronous" || text == "sync") return TrainMode::kSynchronous;
  if (text == "pipelined") return TrainMode::kPipelined;
  throw_invalid_argument("mode must be 'synchronous' or 'pipelined', not '" + text + "'");
}

constexpr Range kPositive{.lo = 0, .lo_open = true};
constexpr Range kNonNegative{.lo = 0};
constexpr Range kUnit{.lo = 0, .hi = 1};
constexpr Range kUnitOpenTop{.lo = 0, .hi = 1, .hi_open = true};
constexpr Range kAtLeastOne{.lo = 1};

std::vector<ConfigKey> run_keys() {
  std::vector<ConfigKey> k;
  k.push_back(plain(
      "env", [](TrainConfig & c) -> auto& { return c.env; }));
  k.push_back(plain(
      "expert", [](TrainConfig & c) -> auto& { return c.expert_path; }));
  k.push_back(plain(
      "out", [](TrainConfig & c) -> auto& { return c.out_dir; }));
  k.push_back(number(
      "total_frames", [](TrainConfig & c) -> auto& { return c.total_frames; }, kPositive));
  k.push_back(number(
      "seed", [](TrainConfig & c) -> auto& { return c.seed; }));
  k.push_back(number("num_envs", [](TrainConfig & c) -> auto& { return c.num_envs; }, {.lo = 1, .hi = 4096}));
  k.push_back(number("rollout_steps", [](TrainConfig & c) -> auto& { return c.rollout_steps; }, {.lo = 1, .hi = 1000}));
  k.push_back(number(
      "gamma", [](TrainConfig & c) -> auto& { return c.gamma; }, kUnit));
  k.push_back(plain(
      "clip_rewards", [](TrainConfig & c) -> auto& { return c.clip_rewards; }));
  k.push_back(number(
      "a2c_coef", [](TrainConfig & c) -> auto& { return c.a2c_coef; }, kNonNegative));
  k.push_back(number(
      "value_coef", [](TrainConfig & c) -> auto& { return c.value_coef; }, kNonNegative));
  k.push_back(number(
      "entropy_coef", [](TrainConfig & c) -> auto& { return c.entropy_coef; }, kNonNegative));
  k.push_back(number(
      "expert_coef", [](TrainConfig & c) -> auto& { return c.expert_coef; }, kNonNegative));
  k.push_back(number("expert_batch", [](TrainConfig & c) -> auto& { return c.expert_batch; }, {.lo = 1, .hi = 65536}));
  k.push_back(named(
      "expert_advantage", [](TrainConfig & c) -> auto& { return c.expert_advantage; },
      [](const std::string& s) { return nn::parse_expert_advantage(s); },
      [](ExpertAdvantage a) { return nn::to_string(a); }));
  k.push_back(plain(
      "expert_state_resets", [](TrainConfig & c) -> auto& { return c.expert_state_resets; }));
  k.push_back(number(
      "expert_reset_probability", [](TrainConfig & c) -> auto& { return c.expert_reset_probability; }, kUnit));
  k.push_back(number(
      "fc_units", [](TrainConfig & c) -> auto& { return c.fc_units; }));
  k.push_back(named(
      "mode", [](TrainConfig & c) -> auto& { return c.mode; }, parse_mode, mode_name));
  k.push_back(threads(
      "actor_threads", [](TrainConfig & c) -> auto& { return c.actor_threads; }));
  k.push_back(threads(
      "nn_threads", [](TrainConfig & c) -> auto& { return c.nn_threads; }));
  k.push_back(number(
      "log_interval_updates", [](TrainConfig & c) -> auto& { return c.log_interval_updates; }, kAtLeastOne));
  k.push_back(number(
      "checkpoint_interval_updates", [](TrainConfig & c) -> auto& { return c.checkpoint_interval_updates; },
      kAtLeastOne));
  k.push_back(number(
      "eval_interval_updates", [](TrainConfig & c) -> auto& { return c.eval_interval_updates; }, kNonNegative));
  k.push_back(number(
      "eval_episodes", [](TrainConfig & c) -> auto& { return c.eval_episodes; }, kAtLeastOne));
  k.push_back(plain(
      "progress_bar", [](TrainConfig & c) -> auto& { return c.progress_bar; }));
  k.push_back(named(
      "optimizer", [](TrainConfig & c) -> auto& { return c.optimizer; }, parse_optimizer,
      [](OptimizerKind o) { return to_string(o); }));
  return k;
}

void add_first_order_keys(std::vector<ConfigKey>& k) {
  k.push_back(number(
      "sgd.learning_rate", [](TrainConfig & c) -> auto& { return c.sgd.learning_rate; }, kPositive));
  k.push_back(number(
      "sgd.momentum", [](TrainConfig & c) -> auto& { return c.sgd.momentum; }, kUnitOpenTop));
  k.push_back(number(
      "sgd.max_grad_norm", [](TrainConfig & c) -> auto& { return c.sgd.max_grad_norm; }, kNonNegative));
  k.push_back(number(
      "rmsprop.learning_rate", [](TrainConfig & c) -> auto& { return c.rmsprop.learning_rate; }, kPositive));
  k.push_back(number(
      "rmsprop.alpha", [](TrainConfig & c) -> auto& { return c.rmsprop.alpha; }, kUnitOpenTop));
  k.push_back(number(
      "rmsprop.epsilon", [](TrainConfig & c) -> auto& { return c.rmsprop.epsilon; }, kPositive));
  k.push_back(number(
      "rmsprop.max_grad_norm", [](TrainConfig & c) -> auto& { return c.rmsprop.max_grad_norm; }, kNonNegative));
}

// K-FAC's ranges are KfacConfig::validate()'s (kfac/config.h): type checks only here.
void add_kfac_keys(std::vector<ConfigKey>& k) {
  k.push_back(number(
      "kfac.learning_rate", [](TrainConfig & c) -> auto& { return c.kfac.learning_rate; }));
  k.push_back(number(
      "kfac.momentum", [](TrainConfig & c) -> auto& { return c.kfac.momentum; }));
  k.push_back(number(
      "kfac.kl_clip", [](TrainConfig & c) -> auto& { return c.kfac.kl_clip; }));
  k.push_back(number(
      "kfac.damping", [](TrainConfig & c) -> auto& { return c.kfac.damping; }));
  k.push_back(number(
      "kfac.stats_decay", [](TrainConfig & c) -> auto& { return c.kfac.stats_decay; }));
  k.push_back(number(
      "kfac.cold_iterations", [](TrainConfig & c) -> auto& { return c.kfac.cold_iterations; }));
  k.push_back(number(
      "kfac.cold_max_grad_norm", [](TrainConfig & c) -> auto& { return c.kfac.cold_max_grad_norm; }));
  k.push_back(number(
      "kfac.refresh_interval_updates", [](TrainConfig & c) -> auto& { return c.kfac.refresh_interval_updates; }));
  k.push_back(number(
      "kfac.refresh_lag_updates", [](TrainConfig & c) -> auto& { return c.kfac.refresh_lag_updates; }));
  k.push_back(plain(
      "kfac.background_refresh", [](TrainConfig & c) -> auto& { return c.kfac.background_refresh; }));
  k.push_back(number(
      "kfac.refresh_thread_nice", [](TrainConfig & c) -> auto& { return c.kfac.refresh_thread_nice; }));
  k.push_back(number(
      "kfac.eigen_max_dim", [](TrainConfig & c) -> auto& { return c.kfac.eigen_max_dim; }));
  k.push_back(number(
      "kfac.lr_decay_updates", [](TrainConfig & c) -> auto& { return c.kfac.lr_decay_updates; }));
  k.push_back(number(
      "kfac.stats_sample_fraction", [](TrainConfig & c) -> auto& { return c.kfac.stats_sample_fraction; }));
  k.push_back(number(
      "kfac.stats_min_samples", [](TrainConfig & c) -> auto& { return c.kfac.stats_min_samples; }));
  k.push_back(number(
      "kfac.stats_conv_location_stride", [](TrainConfig & c) -> auto& { return c.kfac.stats_conv_location_stride; }));
  k.push_back(number(
      "kfac.stats_conv_max_locations", [](TrainConfig & c) -> auto& { return c.kfac.stats_conv_max_locations; }));
  k.push_back(number(
      "kfac.stats_interval_updates", [](TrainConfig & c) -> auto& { return c.kfac.stats_interval_updates; }));
  k.push_back(number(
      "kfac.low_rank_a_rank", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_a_rank; }));
  k.push_back(number(
      "kfac.low_rank_oversampling", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_oversampling; }));
  k.push_back(number(
      "kfac.low_rank_power_iterations", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_power_iterations; }));
  k.push_back(plain(
      "kfac.low_rank_warm_start", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_warm_start; }));
  k.push_back(number(
      "kfac.low_rank_g_tolerance", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_g_tolerance; }));
}

void add_preprocess_keys(std::vector<ConfigKey>& k) {
  k.push_back(number("preprocess.frame_skip", [](TrainConfig & c) -> auto& { return c.preprocess.frame_skip; },
                     {.lo = 1, .hi = 64}));
  k.push_back(plain(
      "preprocess.max_pool", [](TrainConfig & c) -> auto& { return c.preprocess.max_pool; }));
  k.push_back(number(
      "preprocess.sticky_action_prob", [](TrainConfig & c) -> auto& { return c.preprocess.sticky_action_prob; },
      kUnitOpenTop));
  k.push_back(number("preprocess.noop_max", [](TrainConfig & c) -> auto& { return c.preprocess.noop_max; },
                     {.lo = 0, .hi = 100000}));
  k.push_back(plain(
      "preprocess.episodic_life", [](TrainConfig & c) -> auto& { return c.preprocess.episodic_life; }));
  k.push_back(number(
      "preprocess.max_episode_steps", [](TrainConfig & c) -> auto& { return c.preprocess.max_episode_steps; },
      kNonNegative));
  k.push_back(
      number("preprocess.width", [](TrainConfig & c) -> auto& { return c.preprocess.width; }, {.lo = 0, .hi = 4096}));
  k.push_back(
      number("preprocess.height", [](TrainConfig & c) -> auto& { return c.preprocess.height; }, {.lo = 0, .hi = 4096}));
  k.push_back(number("preprocess.frame_stack", [](TrainConfig & c) -> auto& { return c.preprocess.frame_stack; },
                     {.lo = 1, .hi = 64}));
  k.push_back(plain(
      "preprocess.mask_hud", [](TrainConfig & c) -> auto& { return c.preprocess.mask_hud; }));
}

}  // namespace

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> k = run_keys();
    add_first_order_keys(k);
    add_kfac_keys(k);
    add_preprocess_keys(k);
    return k;
  }();
  return keys;
}

const ConfigKey* find_config_key(std::string_view path) {
  for (const ConfigKey& k : config_keys()) {
    if (k.path == path) return &k;
  }
  return nullptr;
}

}  // namespace xacktr::runtime::detail
