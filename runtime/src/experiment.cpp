#include "xacktr/runtime/experiment.h"

#include <nlohmann/json.hpp>
#include <set>

#include "train_config_keys.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/emu/registry.h"
#include "xacktr/nn/network.h"
#include "xacktr/runtime/evaluate.h"
#include "xacktr/runtime/trainer.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace {

using nlohmann::json;

void write_json(const std::filesystem::path& path, const json& j) { write_text_file_atomic(path, j.dump(2) + "\n"); }

json read_json(const std::filesystem::path& path) {
  try {
    return json::parse(read_text_file(path));
  } catch (const json::parse_error& e) {
    throw_bad_input(path.string(), std::string("not valid JSON: ") + e.what());
  }
}

// `over` merged into `base` key by key (objects recursively; anything else replaces).
void merge_into(json& base, const json& over) {
  for (const auto& [key, value] : over.items()) {
    if (value.is_object() && base.contains(key) && base[key].is_object()) {
      merge_into(base[key], value);
    } else {
      base[key] = value;
    }
  }
}

bool valid_name(const std::string& name) {
  return !name.empty() && name.size() <= 64 && name != "." && name != ".." &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
                  c == '.';
         });
}

template <typename Fn>
void for_keys(const json& object, const std::string& where, const std::set<std::string>& allowed, Fn&& fn) {
  if (!object.is_object()) throw_invalid_argument(where + " must be a JSON object");
  for (const auto& [key, value] : object.items()) {
    // NOLINTNEXTLINE(performance-inefficient-string-concatenation): built once, then thrown
    if (allowed.count(key) == 0) throw_invalid_argument(where + ": unknown key '" + key + "'");
    fn(key, value);
  }
}

void parse_settings(const json& list, const json& base, ExperimentSpec& spec) {
  if (!list.is_array() || list.empty()) throw_invalid_argument("settings must be a non-empty array");
  for (const auto& entry : list) {
    ExperimentSetting s;
    json config = base;
    for_keys(entry, "a setting", {"name", "config", "seeds"}, [&](const std::string& key, const json& value) {
      if (key == "name") s.name = value.get<std::string>();
      if (key == "seeds") s.seeds = value.get<std::vector<std::uint64_t>>();
      if (key == "config") {
        if (!value.is_object()) throw_invalid_argument("setting config must be a JSON object");
        merge_into(config, value);
      }
    });
    if (!valid_name(s.name)) throw_invalid_argument("setting name '" + s.name + "' is not [A-Za-z0-9._-]{1,64}");
    for (const auto& other : spec.settings) {
      if (other.name == s.name) throw_invalid_argument("setting name '" + s.name + "' appears twice");
    }
    s.config_json = config.dump();
    spec.settings.push_back(std::move(s));
  }
}

void parse_spec(const json& root, ExperimentSpec& spec) {
  json base = json::object();
  if (root.contains("base")) base = root.at("base");
  if (!base.is_object()) throw_invalid_argument("base must be a JSON object");
  for_keys(root, "the spec", {"name", "seeds", "base", "settings", "dataset", "threshold", "eval"},
           [&](const std::string& key, const json& value) {
             if (key == "name") spec.name = value.get<std::string>();
             if (key == "seeds") spec.seeds = value.get<std::vector<std::uint64_t>>();
             if (key == "threshold") spec.threshold = value.get<double>();
             if (key == "dataset") {
               for_keys(value, "dataset", {"env", "episodes", "mask"}, [&](const std::string& k, const json& v) {
                 if (k == "env") spec.dataset_env = v.get<std::string>();
                 if (k == "episodes") spec.dataset_episodes = v.get<int>();
                 if (k == "mask") {
                   try {
                     spec.dataset_mask = detail::mask_from_json(v);
                   } catch (const Error& e) {
                     throw_invalid_argument(std::string("dataset: mask: ") + e.what());
                   }
                 }
               });
               if (spec.dataset_env.empty() || spec.dataset_episodes < 1) {
                 throw_invalid_argument("dataset needs an env and episodes >= 1");
               }
             }
             if (key == "eval") {
               for_keys(value, "eval", {"episodes", "seed", "greedy"}, [&](const std::string& k, const json& v) {
                 if (k == "episodes") spec.eval_episodes = v.get<int>();
                 if (k == "seed") spec.eval_seed = v.get<std::uint64_t>();
                 if (k == "greedy") spec.eval_greedy = v.get<bool>();
               });
             }
           });
  if (spec.name.empty()) throw_invalid_argument("name must be set");
  if (!root.contains("settings")) throw_invalid_argument("settings must be set");
  parse_settings(root.at("settings"), base, spec);
  if (spec.seeds.empty()) throw_invalid_argument("seeds must be a non-empty array");
  for (auto& s : spec.settings) {
    if (s.seeds.empty()) s.seeds = spec.seeds;
    if (std::set<std::uint64_t>(s.seeds.begin(), s.seeds.end()).size() != s.seeds.size()) {
      throw_invalid_argument("the seeds of setting '" + s.name + "' must be distinct");
    }
    if (std::find(s.seeds.begin(), s.seeds.end(), spec.eval_seed) != s.seeds.end()) {
      throw_invalid_argument("eval.seed " + std::to_string(spec.eval_seed) + " is also a training seed");
    }
  }
  if (spec.eval_episodes < 1 || spec.eval_episodes > 10000) throw_invalid_argument("eval.episodes must be 1..10000");
}

}  // namespace

ExperimentSpec load_experiment_spec(const std::filesystem::path& path) {
  const json root = read_json(path);
  ExperimentSpec spec;
  try {
    parse_spec(root, spec);
  } catch (const json::exception& e) {
    throw_bad_input(path.string(), std::string("wrong value type: ") + e.what());
  } catch (const Error& e) {
    throw_bad_input(path.string(), e.what());
  }
  return spec;
}

std::vector<ExperimentRun> experiment_runs(const ExperimentSpec& spec, const std::filesystem::path& out) {
  std::vector<ExperimentRun> runs;
  for (const auto& s : spec.settings) {
    for (const std::uint64_t seed : s.seeds) {
      runs.push_back({s.name, seed, out / s.name / ("seed-" + std::to_string(seed))});
    }
  }
  return runs;
}

RunState run_state(const std::filesystem::path& run_dir) {
  if (std::filesystem::exists(run_dir / "final_eval.json")) return RunState::kFinished;
  if (std::filesystem::exists(run_dir / "checkpoint.xckpt")) return RunState::kInterrupted;
  return RunState::kPending;
}

std::filesystem::path write_run_config(const ExperimentSpec& spec, const ExperimentRun& run,
                                       const std::filesystem::path& dataset) {
  const auto setting = std::find_if(spec.settings.begin(), spec.settings.end(),
                                    [&](const ExperimentSetting& s) { return s.name == run.setting; });
  if (setting == spec.settings.end()) throw_invalid_argument("no setting '" + run.setting + "'");
  json config = json::parse(setting->config_json);
  config["seed"] = run.seed;
  config["out"] = run.dir.string();
  config["progress_bar"] = false;
  if (!config.contains("expert") && !dataset.empty()) config["expert"] = dataset.string();
  std::filesystem::create_directories(run.dir);
  auto path = run.dir / "setting.json";
  write_json(path, config);
  (void)load_train_config(path);  // the setting's keys are checked before anything trains
  return path;
}

FinalEvaluation evaluate_finished_run(const ExperimentSpec& spec, const std::filesystem::path& run_dir) {
  const RunModel model = load_run_model(run_dir);
  nn::Network net(model.architecture);
  net.set_params(model.params);
  const auto make = [&](int) {
    return emu::make_preprocessed(emu::make_env(model.config.env), model.config.preprocess);
  };
  const EvalResult r =
      evaluate_policy(net, make, {.episodes = spec.eval_episodes, .seed = spec.eval_seed, .greedy = spec.eval_greedy});
  const auto rows = read_progress_csv(run_dir / "progress.csv");
  FinalEvaluation e{.episodes = spec.eval_episodes,
                    .seed = spec.eval_seed,
                    .greedy = spec.eval_greedy,
                    .update = rows.empty() ? 0 : rows.back().update,
                    .frames = rows.empty() ? 0 : rows.back().frames,
                    .mean_return = r.mean_return,
                    .median_return = r.median_return,
                    .returns = r.returns};
  json reached = json::array();  // in the env's milestone order
  for (std::size_t m = 0; m < r.milestone_names.size(); ++m) {
    e.milestones.emplace_back(r.milestone_names[m], r.episodes_reaching(m));
    reached.push_back({{"name", r.milestone_names[m]}, {"episodes", e.milestones.back().second}});
  }
  write_json(run_dir / "final_eval.json", {{"episodes", e.episodes},
                                           {"seed", e.seed},
                                           {"greedy", e.greedy},
                                           {"update", e.update},
                                           {"frames", e.frames},
                                           {"mean_return", e.mean_return},
                                           {"median_return", e.median_return},
                                           {"returns", e.returns},
                                           {"milestones", reached}});
  return e;
}

FinalEvaluation read_final_evaluation(const std::filesystem::path& path) {
  const json j = read_json(path);
  try {
    FinalEvaluation e{.episodes = j.at("episodes").get<int>(),
                      .seed = j.at("seed").get<std::uint64_t>(),
                      .greedy = j.at("greedy").get<bool>(),
                      .update = j.at("update").get<std::int64_t>(),
                      .frames = j.at("frames").get<std::int64_t>(),
                      .mean_return = j.at("mean_return").get<double>(),
                      .median_return = j.at("median_return").get<double>(),
                      .returns = j.at("returns").get<std::vector<double>>()};
    for (const auto& m : j.value("milestones", json::array())) {
      e.milestones.emplace_back(m.at("name").get<std::string>(), m.at("episodes").get<int>());
    }
    return e;
  } catch (const json::exception& error) {
    throw_bad_input(path.string(), std::string("not a final evaluation: ") + error.what());
  }
}

}  // namespace xacktr::runtime
