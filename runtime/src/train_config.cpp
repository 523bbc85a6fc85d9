#include "xacktr/runtime/train_config.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <type_traits>
#include <utility>

#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"

namespace xacktr::runtime {

const char* to_string(OptimizerKind kind) noexcept {
  switch (kind) {
    case OptimizerKind::kKfac:
      return "kfac";
    case OptimizerKind::kSgd:
      return "sgd";
    case OptimizerKind::kRmsprop:
      return "rmsprop";
  }
  return "?";
}

OptimizerKind parse_optimizer(const std::string& text) {
  for (const OptimizerKind k : {OptimizerKind::kKfac, OptimizerKind::kSgd, OptimizerKind::kRmsprop}) {
    if (text == to_string(k)) return k;
  }
  throw_invalid_argument("optimizer must be 'kfac', 'sgd' or 'rmsprop', not '" + text + "'");
}

namespace {

using nlohmann::json;

const char* to_string(TrainMode m) noexcept { return m == TrainMode::kPipelined ? "pipelined" : "synchronous"; }

TrainMode parse_mode(const std::string& text) {
  if (text == "synchronous" || text == "sync") return TrainMode::kSynchronous;
  if (text == "pipelined") return TrainMode::kPipelined;
  throw_invalid_argument("mode must be 'synchronous' or 'pipelined', not '" + text + "'");
}

// Checked conversions of a JSON value: the right JSON type and in range of the field, else
// Error(kInvalidArgument) saying what was found (nlohmann's get<int> wraps 4294967312 to 16 and
// truncates 16.5 to 16).
template <typename Int>
Int get_integer(const json& v) {
  const bool integral = v.is_number_integer();
  if (!integral) throw_invalid_argument("must be an integer, got " + v.dump());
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

// Applies one object's keys to fields, rejecting unknown ones. `reader(key, value)` returns false
// for keys it does not know; an error it throws gets the key's name in front.
template <typename Reader>
void apply_object(const json& object, const std::string& where, Reader&& reader) {
  // `where` names the object inside the file ("" for the top level); the caller adds the file name.
  const std::string prefix = where.empty() ? std::string() : where + ": ";
  if (!object.is_object())
    throw_invalid_argument(prefix + (where.empty() ? "the file" : "it") + " must be a JSON object");
  for (const auto& [key, value] : object.items()) {
    bool known = false;
    try {
      known = reader(key, value);
    } catch (const Error& e) {
      throw_invalid_argument(prefix + key + ": " + e.what());
    } catch (const json::exception& e) {
      throw_invalid_argument(prefix + key + ": wrong value type (" + e.what() + ")");
    }
    // NOLINTNEXTLINE(performance-inefficient-string-concatenation): built once, then thrown
    if (!known) throw_invalid_argument(prefix + "unknown key '" + key + "'");
  }
}

}  // namespace

void TrainConfig::validate() const {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw_invalid_argument("config: " + what);
  };
  require(!env.empty(), "env must be set");
  require(total_frames > 0, "total_frames must be positive");
  require(num_envs >= 1 && num_envs <= 4096, "num_envs must be 1..4096");
  require(rollout_steps >= 1 && rollout_steps <= 1000, "rollout_steps must be 1..1000");
  require(gamma >= 0.0F && gamma <= 1.0F, "gamma must be in [0, 1]");
  require(a2c_coef >= 0.0F, "a2c_coef must be >= 0");
  require(value_coef >= 0.0F, "value_coef must be >= 0");
  require(entropy_coef >= 0.0F, "entropy_coef must be >= 0");
  require(expert_coef >= 0.0F, "expert_coef must be >= 0");
  require(expert_batch >= 1 && expert_batch <= 65536, "expert_batch must be 1..65536");
  require(expert_reset_probability >= 0.0F && expert_reset_probability <= 1.0F,
          "expert_reset_probability must be in [0, 1]");
  require(!expert_state_resets || !expert_path.empty(), "expert_state_resets needs an expert dataset");
  require(fc_units >= 1 && fc_units <= 65536, "fc_units must be 1..65536");
  require(actor_threads >= 0 && actor_threads <= 256, "actor_threads must be 0..256");
  require(nn_threads >= 0 && nn_threads <= 256, "nn_threads must be 0..256");
  require(log_interval_updates >= 1, "log_interval_updates must be >= 1");
  require(checkpoint_interval_updates >= 1, "checkpoint_interval_updates must be >= 1");
  require(eval_interval_updates >= 0, "eval_interval_updates must be >= 0");
  require(eval_episodes >= 1, "eval_episodes must be >= 1");
  const auto& p = preprocess;
  require(p.frame_skip >= 1 && p.frame_skip <= 64, "preprocess.frame_skip must be 1..64");
  require(p.sticky_action_prob >= 0.0 && p.sticky_action_prob < 1.0, "preprocess.sticky_action_prob must be in [0, 1)");
  require(p.noop_max >= 0 && p.noop_max <= 100000, "preprocess.noop_max must be 0..100000");
  require(p.max_episode_steps >= 0, "preprocess.max_episode_steps must be >= 0");
  require(p.width >= 0 && p.width <= 4096 && p.height >= 0 && p.height <= 4096,
          "preprocess.width and height must be 0..4096");
  require((p.width == 0) == (p.height == 0), "preprocess.width and height must both be 0 (no resize) or both set");
  require(p.frame_stack >= 1 && p.frame_stack <= 64, "preprocess.frame_stack must be 1..64");
  require(sgd.learning_rate > 0.0F, "sgd.learning_rate must be > 0");
  require(sgd.momentum >= 0.0F && sgd.momentum < 1.0F, "sgd.momentum must be in [0, 1)");
  require(sgd.max_grad_norm >= 0.0F, "sgd.max_grad_norm must be >= 0");
  require(rmsprop.learning_rate > 0.0F, "rmsprop.learning_rate must be > 0");
  require(rmsprop.alpha >= 0.0F && rmsprop.alpha < 1.0F, "rmsprop.alpha must be in [0, 1)");
  require(rmsprop.epsilon > 0.0F, "rmsprop.epsilon must be > 0");
  require(rmsprop.max_grad_norm >= 0.0F, "rmsprop.max_grad_norm must be >= 0");
  kfac.validate();
}

TrainConfig load_train_config(const std::filesystem::path& path, TrainConfig base) {
  return parse_train_config(read_text_file(path), path.string(), std::move(base));
}

TrainConfig parse_train_config(std::string_view text, const std::string& source, TrainConfig c) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number no double holds (1e400)
    throw_bad_input(source, std::string("not valid JSON: ") + e.what());
  }
  try {
    apply_object(root, "", [&](const std::string& k, const json& v) {
      if (k == "env")
        c.env = v.get<std::string>();
      else if (k == "expert")
        c.expert_path = v.get<std::string>();
      else if (k == "out")
        c.out_dir = v.get<std::string>();
      else if (k == "total_frames")
        c.total_frames = get_integer<std::int64_t>(v);
      else if (k == "seed")
        c.seed = get_integer<std::uint64_t>(v);
      else if (k == "num_envs")
        c.num_envs = get_integer<int>(v);
      else if (k == "rollout_steps")
        c.rollout_steps = get_integer<int>(v);
      else if (k == "gamma")
        c.gamma = get_real<float>(v);
      else if (k == "clip_rewards")
        c.clip_rewards = v.get<bool>();
      else if (k == "a2c_coef")
        c.a2c_coef = get_real<float>(v);
      else if (k == "optimizer")
        c.optimizer = parse_optimizer(v.get<std::string>());
      else if (k == "sgd")
        apply_object(v, "sgd", [&](const std::string& kk, const json& vv) {
          if (kk == "learning_rate")
            c.sgd.learning_rate = get_real<float>(vv);
          else if (kk == "momentum")
            c.sgd.momentum = get_real<float>(vv);
          else if (kk == "max_grad_norm")
            c.sgd.max_grad_norm = get_real<float>(vv);
          else
            return false;
          return true;
        });
      else if (k == "rmsprop")
        apply_object(v, "rmsprop", [&](const std::string& kk, const json& vv) {
          if (kk == "learning_rate")
            c.rmsprop.learning_rate = get_real<float>(vv);
          else if (kk == "alpha")
            c.rmsprop.alpha = get_real<float>(vv);
          else if (kk == "epsilon")
            c.rmsprop.epsilon = get_real<float>(vv);
          else if (kk == "max_grad_norm")
            c.rmsprop.max_grad_norm = get_real<float>(vv);
          else
            return false;
          return true;
        });
      else if (k == "value_coef")
        c.value_coef = get_real<float>(v);
      else if (k == "entropy_coef")
        c.entropy_coef = get_real<float>(v);
      else if (k == "expert_coef")
        c.expert_coef = get_real<float>(v);
      else if (k == "expert_batch")
        c.expert_batch = get_integer<int>(v);
      else if (k == "expert_advantage")
        c.expert_advantage = nn::parse_expert_advantage(v.get<std::string>());
      else if (k == "expert_state_resets")
        c.expert_state_resets = v.get<bool>();
      else if (k == "expert_reset_probability")
        c.expert_reset_probability = get_real<float>(v);
      else if (k == "fc_units")
        c.fc_units = get_integer<int>(v);
      else if (k == "mode")
        c.mode = parse_mode(v.get<std::string>());
      else if (k == "actor_threads")
        c.actor_threads = get_integer<int>(v);
      else if (k == "nn_threads")
        c.nn_threads = get_integer<int>(v);
      else if (k == "log_interval_updates")
        c.log_interval_updates = get_integer<int>(v);
      else if (k == "checkpoint_interval_updates")
        c.checkpoint_interval_updates = get_integer<int>(v);
      else if (k == "eval_interval_updates")
        c.eval_interval_updates = get_integer<int>(v);
      else if (k == "eval_episodes")
        c.eval_episodes = get_integer<int>(v);
      else if (k == "progress_bar")
        c.progress_bar = v.get<bool>();
      else if (k == "kfac") {
        apply_object(v, "kfac", [&](const std::string& kk, const json& vv) {
          auto& f = c.kfac;
          if (kk == "learning_rate")
            f.learning_rate = get_real<float>(vv);
          else if (kk == "momentum")
            f.momentum = get_real<float>(vv);
          else if (kk == "kl_clip")
            f.kl_clip = get_real<float>(vv);
          else if (kk == "damping")
            f.damping = get_real<float>(vv);
          else if (kk == "stats_decay")
            f.stats_decay = get_real<float>(vv);
          else if (kk == "cold_iterations")
            f.cold_iterations = get_integer<int>(vv);
          else if (kk == "cold_max_grad_norm")
            f.cold_max_grad_norm = get_real<float>(vv);
          else if (kk == "refresh_interval_updates")
            f.refresh_interval_updates = get_integer<int>(vv);
          else if (kk == "refresh_lag_updates")
            f.refresh_lag_updates = get_integer<int>(vv);
          else if (kk == "background_refresh")
            f.background_refresh = vv.get<bool>();
          else if (kk == "refresh_thread_nice")
            f.refresh_thread_nice = get_integer<int>(vv);
          else if (kk == "eigen_max_dim")
            f.eigen_max_dim = get_integer<int>(vv);
          else if (kk == "lr_decay_updates")
            f.lr_decay_updates = get_integer<std::int64_t>(vv);
          else if (kk == "stats_sample_fraction")
            f.stats_sample_fraction = get_real<float>(vv);
          else if (kk == "stats_min_samples")
            f.stats_min_samples = get_integer<int>(vv);
          else if (kk == "stats_conv_location_stride")
            f.stats_conv_location_stride = get_integer<int>(vv);
          else if (kk == "low_rank_g_tolerance")
            f.low_rank_g_tolerance = get_real<float>(vv);
          else if (kk == "stats_conv_max_locations")
            f.stats_conv_max_locations = get_integer<int>(vv);
          else if (kk == "stats_interval_updates")
            f.stats_interval_updates = get_integer<int>(vv);
          else if (kk == "low_rank_a_rank")
            f.low_rank_a_rank = get_integer<int>(vv);
          else if (kk == "low_rank_oversampling")
            f.low_rank_oversampling = get_integer<int>(vv);
          else if (kk == "low_rank_power_iterations")
            f.low_rank_power_iterations = get_integer<int>(vv);
          else if (kk == "low_rank_warm_start")
            f.low_rank_warm_start = vv.get<bool>();
          else
            return false;
          return true;
        });
      } else if (k == "preprocess") {
        apply_object(v, "preprocess", [&](const std::string& kk, const json& vv) {
          auto& p = c.preprocess;
          if (kk == "frame_skip")
            p.frame_skip = get_integer<int>(vv);
          else if (kk == "max_pool")
            p.max_pool = vv.get<bool>();
          else if (kk == "sticky_action_prob")
            p.sticky_action_prob = get_real<double>(vv);
          else if (kk == "noop_max")
            p.noop_max = get_integer<int>(vv);
          else if (kk == "episodic_life")
            p.episodic_life = vv.get<bool>();
          else if (kk == "max_episode_steps")
            p.max_episode_steps = get_integer<int>(vv);
          else if (kk == "width")
            p.width = get_integer<int>(vv);
          else if (kk == "height")
            p.height = get_integer<int>(vv);
          else if (kk == "frame_stack")
            p.frame_stack = get_integer<int>(vv);
          else if (kk == "mask_hud")
            p.mask_hud = vv.get<bool>();
          else
            return false;
          return true;
        });
      } else {
        return false;
      }
      return true;
    });
    c.validate();
  } catch (const json::exception& e) {
    throw_bad_input(source, std::string("wrong value type: ") + e.what());
  } catch (const Error& e) {
    throw_bad_input(source, e.what());
  }
  return c;
}

std::string train_config_json(const TrainConfig& c) {
  json j;
  j["env"] = c.env;
  j["expert"] = c.expert_path;
  j["out"] = c.out_dir.string();
  j["total_frames"] = c.total_frames;
  j["seed"] = c.seed;
  j["num_envs"] = c.num_envs;
  j["rollout_steps"] = c.rollout_steps;
  j["gamma"] = c.gamma;
  j["clip_rewards"] = c.clip_rewards;
  j["a2c_coef"] = c.a2c_coef;
  j["value_coef"] = c.value_coef;
  j["entropy_coef"] = c.entropy_coef;
  j["expert_coef"] = c.expert_coef;
  j["expert_batch"] = c.expert_batch;
  j["expert_advantage"] = std::string(nn::to_string(c.expert_advantage));
  j["expert_state_resets"] = c.expert_state_resets;
  j["expert_reset_probability"] = c.expert_reset_probability;
  j["fc_units"] = c.fc_units;
  j["mode"] = to_string(c.mode);
  j["actor_threads"] = c.actor_threads;
  j["nn_threads"] = c.nn_threads;
  j["log_interval_updates"] = c.log_interval_updates;
  j["checkpoint_interval_updates"] = c.checkpoint_interval_updates;
  j["eval_interval_updates"] = c.eval_interval_updates;
  j["eval_episodes"] = c.eval_episodes;
  j["progress_bar"] = c.progress_bar;
  j["optimizer"] = to_string(c.optimizer);
  j["sgd"] = {
      {"learning_rate", c.sgd.learning_rate}, {"momentum", c.sgd.momentum}, {"max_grad_norm", c.sgd.max_grad_norm}};
  j["rmsprop"] = {{"learning_rate", c.rmsprop.learning_rate},
                  {"alpha", c.rmsprop.alpha},
                  {"epsilon", c.rmsprop.epsilon},
                  {"max_grad_norm", c.rmsprop.max_grad_norm}};
  const auto& f = c.kfac;
  j["kfac"] = {{"learning_rate", f.learning_rate},
               {"momentum", f.momentum},
               {"kl_clip", f.kl_clip},
               {"damping", f.damping},
               {"stats_decay", f.stats_decay},
               {"cold_iterations", f.cold_iterations},
               {"cold_max_grad_norm", f.cold_max_grad_norm},
               {"refresh_interval_updates", f.refresh_interval_updates},
               {"refresh_lag_updates", f.refresh_lag_updates},
               {"background_refresh", f.background_refresh},
               {"refresh_thread_nice", f.refresh_thread_nice},
               {"eigen_max_dim", f.eigen_max_dim},
               {"lr_decay_updates", f.lr_decay_updates},
               {"stats_sample_fraction", f.stats_sample_fraction},
               {"stats_min_samples", f.stats_min_samples},
               {"stats_conv_location_stride", f.stats_conv_location_stride},
               {"stats_conv_max_locations", f.stats_conv_max_locations},
               {"stats_interval_updates", f.stats_interval_updates},
               {"low_rank_a_rank", f.low_rank_a_rank},
               {"low_rank_oversampling", f.low_rank_oversampling},
               {"low_rank_power_iterations", f.low_rank_power_iterations},
               {"low_rank_warm_start", f.low_rank_warm_start},
               {"low_rank_g_tolerance", f.low_rank_g_tolerance}};
  const auto& p = c.preprocess;
  j["preprocess"] = {{"frame_skip", p.frame_skip},
                     {"max_pool", p.max_pool},
                     {"sticky_action_prob", p.sticky_action_prob},
                     {"noop_max", p.noop_max},
                     {"episodic_life", p.episodic_life},
                     {"max_episode_steps", p.max_episode_steps},
                     {"width", p.width},
                     {"height", p.height},
                     {"frame_stack", p.frame_stack},
                     {"mask_hud", p.mask_hud}};
  return j.dump(2) + "\n";
}

}  // namespace xacktr::runtime
