#include "xacktr/runtime/train_config.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <thread>
#include <utility>

#include "train_config_keys.h"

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

bool is_group(const std::string& path) {
  const std::string prefix = path + ".";
  const auto& keys = detail::config_keys();
  return std::any_of(keys.begin(), keys.end(), [&](const detail::ConfigKey& k) { return k.path.starts_with(prefix); });
}

// Reads one object of the file (`prefix`: "" for the top level, else "kfac." and so on): every
// key must be in the schema. Errors name the object and the key ("kfac: damping: ...").
void read_object(TrainConfig& c, const json& object, const std::string& prefix) {
  const std::string where = prefix.empty() ? std::string() : prefix.substr(0, prefix.size() - 1) + ": ";
  if (!object.is_object())
    throw_invalid_argument(where + (prefix.empty() ? "the file" : "it") + " must be a JSON object");
  for (const auto& [key, value] : object.items()) {
    const std::string path = prefix + key;
    if (const detail::ConfigKey* k = detail::find_config_key(path)) {
      try {
        k->read(c, value);
      } catch (const Error& e) {
        throw_invalid_argument(where + key + ": " + e.what());
      }
    } else if (is_group(path)) {
      read_object(c, value, path + ".");
    } else {
      // NOLINTNEXTLINE(performance-inefficient-string-concatenation): built once, then thrown
      throw_invalid_argument(where + "unknown key '" + key + "'");
    }
  }
}

}  // namespace

void TrainConfig::validate() const {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw_invalid_argument("config: " + what);
  };
  require(!env.empty(), "env must be set");
  for (const detail::ConfigKey& k : detail::config_keys()) {
    if (!k.check) continue;
    try {
      k.check(*this);
    } catch (const Error& e) {
      throw_invalid_argument(std::string("config: ") + e.what());
    }
  }
  require(!expert_state_resets || !expert_path.empty(), "expert_state_resets needs an expert dataset");
  require(stop_at_eval_mean == 0.0 || eval_interval_updates > 0, "stop_at_eval_mean needs eval_interval_updates");
  require((preprocess.width == 0) == (preprocess.height == 0),
          "preprocess.width and height must both be 0 (no resize) or both set");
  kfac.validate();
}

TrainConfig resolve_threads(TrainConfig c, unsigned cores) {
  if (cores == 0) cores = std::max(1U, std::thread::hardware_concurrency());
  const int n = static_cast<int>(std::min(cores, 256U));
  if (c.nn_threads == kAutoThreads) c.nn_threads = std::min(n, 8);
  if (c.actor_threads == kAutoThreads) c.actor_threads = n <= 8 ? 1 : n / 8;
  return c;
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
    read_object(c, root, "");
    c.validate();
  } catch (const Error& e) {
    throw_bad_input(source, e.what());
  }
  return c;
}

std::string train_config_json(const TrainConfig& c) {
  json j = json::object();
  for (const detail::ConfigKey& k : detail::config_keys()) {
    std::string pointer = "/" + k.path;
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    j[json::json_pointer(pointer)] = k.write(c);
  }
  return j.dump(2) + "\n";
}

TrainConfig set_train_config_key(TrainConfig c, std::string_view assignment, std::string_view origin) {
  const auto eq = assignment.find('=');
  const std::string what = origin.empty() ? "--set " + std::string(assignment) : std::string(origin);
  if (eq == std::string_view::npos || eq == 0)
    throw_invalid_argument(what + ": expected KEY=VALUE, e.g. kfac.kl_clip=0.01");
  const std::string path(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  const detail::ConfigKey* k = detail::find_config_key(path);
  if (k == nullptr) throw_invalid_argument(what + ": unknown key '" + path + "' (docs/training.md lists them)");
  // JSON if it parses (numbers, true, "quoted"), else the text itself (a name, a path, a frame
  // count such as 5M); text keys take anything but a JSON string verbatim (out=123).
  json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded() || (k->text && !value.is_string())) value = text;
  try {
    k->read(c, value);
  } catch (const Error& e) {
    throw_invalid_argument(what + ": " + e.what());
  }
  return c;
}

std::vector<TrainConfigKeyInfo> train_config_schema() {
  const TrainConfig defaults;
  std::vector<TrainConfigKeyInfo> out;
  for (const detail::ConfigKey& k : detail::config_keys()) {
    const json value = k.write(defaults);
    out.push_back({.path = k.path,
                   .default_value = value.dump(),
                   .range = k.range,
                   .doc = k.doc,
                   .flag = k.flag,
                   .is_switch = value.is_boolean()});
  }
  return out;
}

std::string train_config_table() {
  std::string t = "| key | default | allowed | |\n|---|---|---|---|\n";
  for (const TrainConfigKeyInfo& k : train_config_schema()) {
    const json value = json::parse(k.default_value);
    const std::string shown = value.is_string() ? value.get<std::string>() : k.default_value;
    t += "| `";
    t += k.path;
    t += k.flag.empty() ? "`" : "` (`--" + k.flag + "`)";
    t += shown.empty() ? " | none" : " | `" + shown + "`";
    t += " | " + k.range;
    t += " | " + k.doc;
    t += " |\n";
  }
  return t;
}

std::int64_t parse_frame_count(const std::string& text) {
  const std::string what = "'" + text + "' is not a frame count";
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw_invalid_argument(what + " (a number, optionally with k, M or G: 5M, 200k)");
  }
  const std::string suffix = text.substr(used);
  double scale = 1;
  if (suffix == "k" || suffix == "K") {
    scale = 1e3;
  } else if (suffix == "M" || suffix == "m") {
    scale = 1e6;
  } else if (suffix == "G" || suffix == "g") {
    scale = 1e9;
  } else if (!suffix.empty()) {
    throw_invalid_argument(what + ": unknown suffix '" + suffix + "' (use k, M or G)");
  }
  const double frames = value * scale;
  if (!(frames >= 1) || frames > 1e13) throw_invalid_argument(what + ": must be between 1 and 1e13");
  return static_cast<std::int64_t>(frames);
}

std::vector<std::string> train_config_keys() {
  std::vector<std::string> paths;
  for (const detail::ConfigKey& k : detail::config_keys()) paths.push_back(k.path);
  return paths;
}

}  // namespace xacktr::runtime
