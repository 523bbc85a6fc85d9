#include "xacktr/runtime/train_config.h"

#include <nlohmann/json.hpp>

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

// Applies one object's keys to fields, rejecting unknown ones. `reader(key, value)` returns false
// for keys it does not know.
template <typename Reader>
void apply_object(const json& object, const std::string& where, Reader&& reader) {
  // `where` names the object inside the file ("" for the top level); the caller adds the file name.
  const std::string prefix = where.empty() ? std::string() : where + ": ";
  if (!object.is_object())
    throw_invalid_argument(prefix + (where.empty() ? "the file" : "it") + " must be a JSON object");
  for (const auto& [key, value] : object.items()) {
    // NOLINTNEXTLINE(performance-inefficient-string-concatenation): built once, then thrown
    if (!reader(key, value)) throw_invalid_argument(prefix + "unknown key '" + key + "'");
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
  require(sgd.learning_rate > 0.0F, "sgd.learning_rate must be > 0");
  require(sgd.momentum >= 0.0F && sgd.momentum < 1.0F, "sgd.momentum must be in [0, 1)");
  require(sgd.max_grad_norm >= 0.0F, "sgd.max_grad_norm must be >= 0");
  require(rmsprop.learning_rate > 0.0F, "rmsprop.learning_rate must be > 0");
  require(rmsprop.alpha >= 0.0F && rmsprop.alpha < 1.0F, "rmsprop.alpha must be in [0, 1)");
  require(rmsprop.epsilon > 0.0F, "rmsprop.epsilon must be > 0");
  require(rmsprop.max_grad_norm >= 0.0F, "rmsprop.max_grad_norm must be >= 0");
  kfac.validate();
}

TrainConfig load_train_config(const std::filesystem::path& path, TrainConfig c) {
  const std::string text = read_text_file(path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw_bad_input(path.string(), std::string("not valid JSON: ") + e.what());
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
        c.total_frames = v.get<std::int64_t>();
      else if (k == "seed")
        c.seed = v.get<std::uint64_t>();
      else if (k == "num_envs")
        c.num_envs = v.get<int>();
      else if (k == "rollout_steps")
        c.rollout_steps = v.get<int>();
      else if (k == "gamma")
        c.gamma = v.get<float>();
      else if (k == "clip_rewards")
        c.clip_rewards = v.get<bool>();
      else if (k == "a2c_coef")
        c.a2c_coef = v.get<float>();
      else if (k == "optimizer")
        c.optimizer = parse_optimizer(v.get<std::string>());
      else if (k == "sgd")
        apply_object(v, "sgd", [&](const std::string& kk, const json& vv) {
          if (kk == "learning_rate")
            c.sgd.learning_rate = vv.get<float>();
          else if (kk == "momentum")
            c.sgd.momentum = vv.get<float>();
          else if (kk == "max_grad_norm")
            c.sgd.max_grad_norm = vv.get<float>();
          else
            return false;
          return true;
        });
      else if (k == "rmsprop")
        apply_object(v, "rmsprop", [&](const std::string& kk, const json& vv) {
          if (kk == "learning_rate")
            c.rmsprop.learning_rate = vv.get<float>();
          else if (kk == "alpha")
            c.rmsprop.alpha = vv.get<float>();
          else if (kk == "epsilon")
            c.rmsprop.epsilon = vv.get<float>();
          else if (kk == "max_grad_norm")
            c.rmsprop.max_grad_norm = vv.get<float>();
          else
            return false;
          return true;
        });
      else if (k == "value_coef")
        c.value_coef = v.get<float>();
      else if (k == "entropy_coef")
        c.entropy_coef = v.get<float>();
      else if (k == "expert_coef")
        c.expert_coef = v.get<float>();
      else if (k == "expert_batch")
        c.expert_batch = v.get<int>();
      else if (k == "expert_advantage")
        c.expert_advantage = nn::parse_expert_advantage(v.get<std::string>());
      else if (k == "expert_state_resets")
        c.expert_state_resets = v.get<bool>();
      else if (k == "expert_reset_probability")
        c.expert_reset_probability = v.get<float>();
      else if (k == "fc_units")
        c.fc_units = v.get<int>();
      else if (k == "mode")
        c.mode = parse_mode(v.get<std::string>());
      else if (k == "actor_threads")
        c.actor_threads = v.get<int>();
      else if (k == "nn_threads")
        c.nn_threads = v.get<int>();
      else if (k == "log_interval_updates")
        c.log_interval_updates = v.get<int>();
      else if (k == "checkpoint_interval_updates")
        c.checkpoint_interval_updates = v.get<int>();
      else if (k == "eval_interval_updates")
        c.eval_interval_updates = v.get<int>();
      else if (k == "eval_episodes")
        c.eval_episodes = v.get<int>();
      else if (k == "progress_bar")
        c.progress_bar = v.get<bool>();
      else if (k == "kfac") {
        apply_object(v, "kfac", [&](const std::string& kk, const json& vv) {
          auto& f = c.kfac;
          if (kk == "learning_rate")
            f.learning_rate = vv.get<float>();
          else if (kk == "momentum")
            f.momentum = vv.get<float>();
          else if (kk == "kl_clip")
            f.kl_clip = vv.get<float>();
          else if (kk == "damping")
            f.damping = vv.get<float>();
          else if (kk == "stats_decay")
            f.stats_decay = vv.get<float>();
          else if (kk == "cold_iterations")
            f.cold_iterations = vv.get<int>();
          else if (kk == "cold_max_grad_norm")
            f.cold_max_grad_norm = vv.get<float>();
          else if (kk == "refresh_interval_updates")
            f.refresh_interval_updates = vv.get<int>();
          else if (kk == "refresh_lag_updates")
            f.refresh_lag_updates = vv.get<int>();
          else if (kk == "background_refresh")
            f.background_refresh = vv.get<bool>();
          else if (kk == "refresh_thread_nice")
            f.refresh_thread_nice = vv.get<int>();
          else if (kk == "eigen_max_dim")
            f.eigen_max_dim = vv.get<int>();
          else if (kk == "lr_decay_updates")
            f.lr_decay_updates = vv.get<std::int64_t>();
          else if (kk == "stats_sample_fraction")
            f.stats_sample_fraction = vv.get<float>();
          else if (kk == "stats_min_samples")
            f.stats_min_samples = vv.get<int>();
          else if (kk == "stats_conv_location_stride")
            f.stats_conv_location_stride = vv.get<int>();
          else if (kk == "low_rank_g_tolerance")
            f.low_rank_g_tolerance = vv.get<float>();
          else if (kk == "stats_conv_max_locations")
            f.stats_conv_max_locations = vv.get<int>();
          else if (kk == "stats_interval_updates")
            f.stats_interval_updates = vv.get<int>();
          else if (kk == "low_rank_a_rank")
            f.low_rank_a_rank = vv.get<int>();
          else if (kk == "low_rank_oversampling")
            f.low_rank_oversampling = vv.get<int>();
          else if (kk == "low_rank_power_iterations")
            f.low_rank_power_iterations = vv.get<int>();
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
            p.frame_skip = vv.get<int>();
          else if (kk == "max_pool")
            p.max_pool = vv.get<bool>();
          else if (kk == "sticky_action_prob")
            p.sticky_action_prob = vv.get<double>();
          else if (kk == "noop_max")
            p.noop_max = vv.get<int>();
          else if (kk == "episodic_life")
            p.episodic_life = vv.get<bool>();
          else if (kk == "max_episode_steps")
            p.max_episode_steps = vv.get<int>();
          else if (kk == "width")
            p.width = vv.get<int>();
          else if (kk == "height")
            p.height = vv.get<int>();
          else if (kk == "frame_stack")
            p.frame_stack = vv.get<int>();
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
    throw_bad_input(path.string(), std::string("wrong value type: ") + e.what());
  } catch (const Error& e) {
    throw_bad_input(path.string(), e.what());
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
