#include "train_config_keys.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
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

// The shortest decimal that reads back as this float, as a double (0.99F: 0.99, not
// 0.9900000095367432): what config.json and the docs show for float fields.
double shortest_decimal(float v) {
  std::array<char, 32> text{};
  const auto end = std::to_chars(text.data(), text.data() + text.size(), v).ptr;
  const double d = std::strtod(std::string(text.data(), end).c_str(), nullptr);
  return static_cast<float>(d) == v ? d : static_cast<double>(v);
}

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
ConfigKey number(const std::string& path, Get get, Range range = {}) {
  using T = FieldOf<Get>;
  constexpr bool kInteger = std::is_integral_v<T>;
  auto check = [path, get, range](const TrainConfig& c) {
    const auto v = static_cast<double>(field(get, c));
    if (!range.holds(v))
      throw_invalid_argument(path + " must be " + range_text(range, kInteger) + ", got " + number_text(v));
  };
  auto read = [get](TrainConfig& c, const json& v) {  // the range is validate()'s, after every key
    if constexpr (kInteger) {
      get(c) = get_integer<T>(v);
    } else {
      get(c) = get_real<T>(v);
    }
  };
  ConfigKey k{.path = path,
              .read = read,
              .write =
                  [get](const TrainConfig& c) {
                    if constexpr (std::is_same_v<T, float>) {
                      return json(shortest_decimal(field(get, c)));
                    } else {
                      return json(field(get, c));
                    }
                  },
              .check = check};
  if (range.lo != -kInf || range.hi != kInf) k.range = range_text(range, kInteger);
  return k;
}

// A frame count: an integer, or text as users write it ("5M", "200k", "1.5M"); written as the
// integer. Range: >= 1.
template <typename Get>
ConfigKey frame_count(std::string path, Get get) {
  ConfigKey k = number(std::move(path), get, {.lo = 1});
  k.read = [get](TrainConfig& c, const json& v) {
    get(c) = v.is_string() ? parse_frame_count(v.get<std::string>()) : get_integer<std::int64_t>(v);
  };
  k.range = ">= 1 (or 5M, 200k)";
  return k;
}

// A boolean or text key, with no range.
template <typename Get>
ConfigKey plain(const std::string& path, Get get) {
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
  return {.path = path, .text = !std::is_same_v<T, bool>, .read = read, .write = write};
}

// A thread count: an integer 0..256, or "auto" (kAutoThreads).
template <typename Get>
ConfigKey threads(const std::string& path, Get get) {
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
    if (n != kAutoThreads && (n < 0 || n > 256)) {
      throw_invalid_argument(path + " must be 0..256 or \"auto\", got " + std::to_string(n));
    }
  };
  return {.path = path, .range = "0..256 or `auto`", .read = read, .write = write, .check = check};
}

// A name key (an enum), through its parse and to_string functions; `names` lists the values.
template <typename Get, typename Parse, typename Name>
ConfigKey named(const std::string& path, Get get, Parse parse, Name name, const std::string& names) {
  auto read = [get, parse](TrainConfig& c, const json& v) {
    if (!v.is_string()) throw_invalid_argument("must be a string, got " + v.dump());
    get(c) = parse(v.get<std::string>());
  };
  return {.path = path, .range = names, .text = true, .read = read, .write = [get, name](const TrainConfig& c) {
            return json(std::string(name(field(get, c))));
          }};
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

// One entry per key: path, field, range, then its line in docs/training.md and its flag.
// The run, the rollout and the A2C loss.
std::vector<ConfigKey> run_keys() {
  std::vector<ConfigKey> k;
  k.push_back(plain(
                  "env", [](TrainConfig & c) -> auto& { return c.env; })
                  .described("the environment (`xacktr envs` lists them)")
                  .with_flag("env"));
  k.push_back(plain(
                  "expert", [](TrainConfig & c) -> auto& { return c.expert_path; })
                  .described("expert dataset (`xacktr expert solve/record`); empty: none")
                  .with_flag("expert"));
  k.push_back(plain(
                  "out", [](TrainConfig & c) -> auto& { return c.out_dir; })
                  .described("the run folder: logs, checkpoints, the final network")
                  .with_flag("out"));
  k.push_back(frame_count(
                  "total_frames", [](TrainConfig & c) -> auto& { return c.total_frames; })
                  .described("raw frames to train for (agent steps × frame skip)")
                  .with_flag("frames"));
  k.push_back(number(
                  "seed", [](TrainConfig & c) -> auto& { return c.seed; })
                  .described("run seed: initial network, episode seeds, sampling")
                  .with_flag("seed"));
  k.push_back(number("num_envs", [](TrainConfig & c) -> auto& { return c.num_envs; }, {.lo = 1, .hi = 4096})
                  .described("environments stepped together (paper: 32)")
                  .with_flag("envs"));
  k.push_back(number("rollout_steps", [](TrainConfig & c) -> auto& { return c.rollout_steps; }, {.lo = 1, .hi = 1000})
                  .described("agent steps per env and update (paper: 20)"));
  k.push_back(number(
                  "gamma", [](TrainConfig & c) -> auto& { return c.gamma; }, kUnit)
                  .described("discount (paper)"));
  k.push_back(plain(
                  "clip_rewards", [](TrainConfig & c) -> auto& { return c.clip_rewards; })
                  .described("learn from sign(reward), as Baselines does on Atari (set it for cartridges)")
                  .with_flag("clip-rewards"));
  k.push_back(number(
                  "a2c_coef", [](TrainConfig & c) -> auto& { return c.a2c_coef; }, kNonNegative)
                  .described("weight of the A2C term; 0: behavioural cloning (the expert loss alone)"));
  k.push_back(number(
                  "value_coef", [](TrainConfig & c) -> auto& { return c.value_coef; }, kNonNegative)
                  .described("weight of the value loss (Baselines)"));
  k.push_back(number(
                  "entropy_coef", [](TrainConfig & c) -> auto& { return c.entropy_coef; }, kNonNegative)
                  .described("weight of the entropy bonus (paper)"));
  return k;
}

void add_expert_keys(std::vector<ConfigKey>& k) {
  k.push_back(number(
                  "expert_coef", [](TrainConfig & c) -> auto& { return c.expert_coef; }, kNonNegative)
                  .described("λ, the weight of the expert loss (paper)"));
  k.push_back(number("expert_batch", [](TrainConfig & c) -> auto& { return c.expert_batch; }, {.lo = 1, .hi = 65536})
                  .described("expert samples per update (paper: 256)"));
  k.push_back(named(
                  "expert_advantage", [](TrainConfig & c) -> auto& { return c.expert_advantage; },
                  [](const std::string& s) { return nn::parse_expert_advantage(s); },
                  [](ExpertAdvantage a) { return nn::to_string(a); }, "`reward`, `actor-critic`, `simple`")
                  .described("the expert loss's advantage estimate (see below)")
                  .with_flag("expert-advantage"));
  k.push_back(plain(
                  "expert_state_resets", [](TrainConfig & c) -> auto& { return c.expert_state_resets; })
                  .described("start episodes in states the expert visited (paper 5.1)")
                  .with_flag("expert-state-resets"));
  k.push_back(
      number(
          "expert_reset_probability", [](TrainConfig & c) -> auto& { return c.expert_reset_probability; }, kUnit)
          .described("share of episode starts from an expert state, with expert_state_resets"));
}

// The network, the threads, the logs and the optimizer's choice.
void add_loop_keys(std::vector<ConfigKey>& k) {
  k.push_back(number(
                  "fc_units", [](TrainConfig & c) -> auto& { return c.fc_units; })
                  .described("units of the network's fully connected layer"));
  k.push_back(
      named(
          "mode", [](TrainConfig & c) -> auto& { return c.mode; }, parse_mode, mode_name, "`synchronous`, `pipelined`")
          .described("synchronous (bit-exact, resumable exactly) or pipelined (acting overlaps learning)")
          .with_flag("mode"));
  k.push_back(threads(
                  "actor_threads", [](TrainConfig & c) -> auto& { return c.actor_threads; })
                  .described("emulator threads (0: the inference thread steps the envs), or `auto`")
                  .with_flag("actor-threads"));
  k.push_back(threads(
                  "nn_threads", [](TrainConfig & c) -> auto& { return c.nn_threads; })
                  .described("threads of the network's passes, or `auto`"));
  k.push_back(number(
                  "log_interval_updates", [](TrainConfig & c) -> auto& { return c.log_interval_updates; }, kAtLeastOne)
                  .described("updates between progress lines and progress.csv rows"));
  k.push_back(number(
                  "checkpoint_interval_updates", [](TrainConfig & c) -> auto& { return c.checkpoint_interval_updates; },
                  kAtLeastOne)
                  .described("updates between checkpoints (one is also written on exit)"));
  k.push_back(
      number(
          "eval_interval_updates", [](TrainConfig & c) -> auto& { return c.eval_interval_updates; }, kNonNegative)
          .described("updates between evaluations on held-out episode seeds; 0: none")
          .with_flag("eval-interval"));
  k.push_back(number(
                  "eval_episodes", [](TrainConfig & c) -> auto& { return c.eval_episodes; }, kAtLeastOne)
                  .described("episodes per periodic evaluation"));
  k.push_back(number(
                  "stop_at_eval_mean", [](TrainConfig & c) -> auto& { return c.stop_at_eval_mean; }, kNonNegative)
                  .described("end the run at the first periodic evaluation with this mean return (0: never)"));
  k.push_back(plain(
                  "progress_bar", [](TrainConfig & c) -> auto& { return c.progress_bar; })
                  .described("the terminal progress bar with ETA, when stdout is a terminal"));
  k.push_back(named(
                  "optimizer", [](TrainConfig & c) -> auto& { return c.optimizer; }, parse_optimizer,
                  [](OptimizerKind o) { return to_string(o); }, "`kfac`, `rmsprop`, `sgd`")
                  .described("K-FAC (ACKTR, the paper), RMSprop (Baselines' A2C) or momentum SGD")
                  .with_flag("optimizer"));
}

void add_first_order_keys(std::vector<ConfigKey>& k) {
  k.push_back(number(
                  "sgd.learning_rate", [](TrainConfig & c) -> auto& { return c.sgd.learning_rate; }, kPositive)
                  .described("momentum SGD: step size (not tuned)"));
  k.push_back(number(
                  "sgd.momentum", [](TrainConfig & c) -> auto& { return c.sgd.momentum; }, kUnitOpenTop)
                  .described("momentum SGD: v ← m v + g, w ← w − lr v"));
  k.push_back(number(
                  "sgd.max_grad_norm", [](TrainConfig & c) -> auto& { return c.sgd.max_grad_norm; }, kNonNegative)
                  .described("momentum SGD: global gradient-norm clip (0: none)"));
  k.push_back(number(
                  "rmsprop.learning_rate", [](TrainConfig & c) -> auto& { return c.rmsprop.learning_rate; }, kPositive)
                  .described("RMSprop: step size, constant (Baselines' `a2c.py`)"));
  k.push_back(number(
                  "rmsprop.alpha", [](TrainConfig & c) -> auto& { return c.rmsprop.alpha; }, kUnitOpenTop)
                  .described("RMSprop: decay of the mean square, which starts at 1 (TensorFlow's RMSProp)"));
  k.push_back(number(
                  "rmsprop.epsilon", [](TrainConfig & c) -> auto& { return c.rmsprop.epsilon; }, kPositive)
                  .described("RMSprop: ε, inside the root (TensorFlow's)"));
  k.push_back(
      number(
          "rmsprop.max_grad_norm", [](TrainConfig & c) -> auto& { return c.rmsprop.max_grad_norm; }, kNonNegative)
          .described("RMSprop: global gradient-norm clip (0: none)"));
}

// A K-FAC key: its range is KfacConfig::validate()'s (kfac/config.h), only the type is checked here.
template <typename Get>
ConfigKey kfac_key(std::string path, Get get, std::string doc) {
  ConfigKey k;
  if constexpr (std::is_same_v<FieldOf<Get>, bool>) {
    k = plain(std::move(path), get);
  } else {
    k = number(std::move(path), get);
  }
  k.range = "kfac/config.h";
  return std::move(k).described(std::move(doc));
}

void add_kfac_keys(std::vector<ConfigKey>& k) {
  k.push_back(kfac_key(
      "kfac.learning_rate", [](TrainConfig & c) -> auto& { return c.kfac.learning_rate; },
      "step size α (paper: 0.125)"));
  k.push_back(kfac_key(
      "kfac.momentum", [](TrainConfig & c) -> auto& { return c.kfac.momentum; },
      "v ← m v + u, w ← w − lr (1 − m) v (Baselines)"));
  k.push_back(kfac_key(
      "kfac.kl_clip", [](TrainConfig & c) -> auto& { return c.kfac.kl_clip; },
      "trust region: the update is scaled by min(1, sqrt(kl_clip / (lr² Σ p·g)))"));
  k.push_back(kfac_key(
      "kfac.damping", [](TrainConfig & c) -> auto& { return c.kfac.damping; },
      "Tikhonov damping added to the Kronecker factors"));
  k.push_back(kfac_key(
      "kfac.stats_decay", [](TrainConfig & c) -> auto& { return c.kfac.stats_decay; },
      "running-average decay of the factors"));
  k.push_back(kfac_key(
      "kfac.cold_iterations", [](TrainConfig & c) -> auto& { return c.kfac.cold_iterations; },
      "first updates done as clipped momentum SGD (Baselines: 10)"));
  k.push_back(kfac_key(
      "kfac.cold_max_grad_norm", [](TrainConfig & c) -> auto& { return c.kfac.cold_max_grad_norm; },
      "gradient-norm clip of those cold updates (≤ 0: off)"));
  k.push_back(kfac_key(
      "kfac.refresh_interval_updates", [](TrainConfig & c) -> auto& { return c.kfac.refresh_interval_updates; },
      "updates between preconditioner refreshes"));
  k.push_back(kfac_key(
      "kfac.refresh_lag_updates", [](TrainConfig & c) -> auto& { return c.kfac.refresh_lag_updates; },
      "a refresh requested at update k is used from k + lag on"));
  k.push_back(kfac_key(
      "kfac.background_refresh", [](TrainConfig & c) -> auto& { return c.kfac.background_refresh; },
      "compute lagged refreshes on a background thread (bit-identical either way)"));
  k.push_back(kfac_key(
      "kfac.refresh_thread_nice", [](TrainConfig & c) -> auto& { return c.kfac.refresh_thread_nice; },
      "nice levels of the refresh thread below the learner"));
  k.push_back(kfac_key(
      "kfac.eigen_max_dim", [](TrainConfig & c) -> auto& { return c.kfac.eigen_max_dim; },
      "layers with a larger factor use factored damping instead of eigendecompositions"));
  k.push_back(kfac_key(
      "kfac.lr_decay_updates", [](TrainConfig & c) -> auto& { return c.kfac.lr_decay_updates; },
      "linear learning-rate decay to 0 over this many updates (0: constant)"));
  k.push_back(kfac_key(
      "kfac.stats_sample_fraction", [](TrainConfig & c) -> auto& { return c.kfac.stats_sample_fraction; },
      "share of the rollout's samples in the statistics (1: all, as Baselines)"));
  k.push_back(kfac_key(
      "kfac.stats_min_samples", [](TrainConfig & c) -> auto& { return c.kfac.stats_min_samples; },
      "at least this many statistics samples per update"));
  k.push_back(kfac_key(
      "kfac.stats_conv_location_stride", [](TrainConfig & c) -> auto& { return c.kfac.stats_conv_location_stride; },
      "conv A factors from every stride-th patch row"));
  k.push_back(kfac_key(
      "kfac.stats_conv_max_locations", [](TrainConfig & c) -> auto& { return c.kfac.stats_conv_max_locations; },
      "at most this many patch rows per example in a conv A factor"));
  k.push_back(kfac_key(
      "kfac.stats_interval_updates", [](TrainConfig & c) -> auto& { return c.kfac.stats_interval_updates; },
      "statistics on every n-th update"));
  k.push_back(kfac_key(
      "kfac.low_rank_a_rank", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_a_rank; },
      "eigenpairs of the fc layer's low-rank A side (0: exact Cholesky solves)"));
  k.push_back(kfac_key(
      "kfac.low_rank_oversampling", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_oversampling; },
      "extra columns of the randomized sketch"));
  k.push_back(kfac_key(
      "kfac.low_rank_power_iterations", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_power_iterations; },
      "subspace iterations of the range finder"));
  k.push_back(kfac_key(
      "kfac.low_rank_warm_start", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_warm_start; },
      "start each range finder from the previous refresh's basis"));
  k.push_back(kfac_key(
      "kfac.low_rank_g_tolerance", [](TrainConfig & c) -> auto& { return c.kfac.low_rank_g_tolerance; },
      "relative tolerance of the truncated G side (0: dense)"));
}

// preprocess.mask: null (the env's HUD) or [x, y, width, height] in raw-frame pixels, each
// 0..4096 (MaskRegion clips it to the frame); mask_from_json reads it.
ConfigKey mask_key() {
  ConfigKey k{.path = "preprocess.mask", .range = "null or [x, y, width, height], each 0..4096"};
  k.read = [](TrainConfig& c, const json& v) { c.preprocess.mask = mask_from_json(v); };
  k.write = [](const TrainConfig& c) {
    if (!c.preprocess.mask) return json(nullptr);
    const emu::Rect& m = *c.preprocess.mask;
    return json::array({m.x, m.y, m.width, m.height});
  };
  k.check = [](const TrainConfig&) {};
  return std::move(k).described(
      "with mask_hud, the region to black out instead of the env's HUD, in raw-frame pixels; null: the env's HUD");
}

void add_preprocess_keys(std::vector<ConfigKey>& k) {
  k.push_back(number("preprocess.frame_skip", [](TrainConfig & c) -> auto& { return c.preprocess.frame_skip; },
                     {.lo = 1, .hi = 64})
                  .described("raw frames per agent step (action repeat)"));
  k.push_back(plain(
                  "preprocess.max_pool", [](TrainConfig & c) -> auto& { return c.preprocess.max_pool; })
                  .described("observe the pixel-wise max of the last two raw frames"));
  k.push_back(number(
                  "preprocess.sticky_action_prob",
                  [](TrainConfig & c) -> auto& { return c.preprocess.sticky_action_prob; }, kUnitOpenTop)
                  .described("per raw frame, probability of repeating the previous action"));
  k.push_back(number("preprocess.noop_max", [](TrainConfig & c) -> auto& { return c.preprocess.noop_max; },
                     {.lo = 0, .hi = 100000})
                  .described("on reset, 1..noop_max raw no-op frames (0: none)"));
  k.push_back(plain(
                  "preprocess.episodic_life", [](TrainConfig & c) -> auto& { return c.preprocess.episodic_life; })
                  .described("a lost life ends the agent's episode (not the game)"));
  k.push_back(number(
                  "preprocess.max_episode_steps",
                  [](TrainConfig & c) -> auto& { return c.preprocess.max_episode_steps; }, kNonNegative)
                  .described("agent steps before truncation (0: the game's own limit only)"));
  k.push_back(
      number("preprocess.width", [](TrainConfig & c) -> auto& { return c.preprocess.width; }, {.lo = 0, .hi = 4096})
          .described("observation width after resizing (0 with height 0: no resize)"));
  k.push_back(
      number("preprocess.height", [](TrainConfig & c) -> auto& { return c.preprocess.height; }, {.lo = 0, .hi = 4096})
          .described("observation height after resizing"));
  k.push_back(number("preprocess.frame_stack", [](TrainConfig & c) -> auto& { return c.preprocess.frame_stack; },
                     {.lo = 1, .hi = 64})
                  .described("frames stacked into one observation"));
  k.push_back(plain(
                  "preprocess.mask_hud", [](TrainConfig & c) -> auto& { return c.preprocess.mask_hud; })
                  .described("black out the game's score and lives area before resizing"));
  k.push_back(mask_key());
}

}  // namespace

std::optional<emu::Rect> mask_from_json(const json& v) {
  if (v.is_null()) return std::nullopt;
  if (!v.is_array() || v.size() != 4) throw_invalid_argument("must be null or [x, y, width, height], got " + v.dump());
  std::array<int, 4> r{};
  for (std::size_t i = 0; i < r.size(); ++i) {
    r[i] = get_integer<int>(v[i]);
    if (r[i] < 0 || r[i] > 4096) throw_invalid_argument("values must be 0..4096, got " + v.dump());
  }
  return emu::Rect{.x = r[0], .y = r[1], .width = r[2], .height = r[3]};
}

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> k = run_keys();
    add_expert_keys(k);
    add_loop_keys(k);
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
