// The config schema (train_config.h): every key of the config file once, with its JSON path, its
// type, its allowed range and how it is read and written. The reader (parse_train_config), the
// writer (train_config_json), validate()'s range checks and `xacktr train --set KEY=VALUE` all
// walk this table, so a new key is one entry here plus its field. Private to runtime/src.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "xacktr/runtime/train_config.h"

namespace xacktr::runtime::detail {

struct ConfigKey {
  std::string path;   // "num_envs", "kfac.kl_clip": the object names and the key, joined by '.'
  std::string doc;    // one line for docs/training.md's table and the flag's help (Markdown)
  std::string range;  // the allowed values as check's errors say them ("1..4096"), or ""
  std::string flag;   // the `xacktr train` flag without "--" ("envs"), or "" (only --set)
  bool text = false;  // the value is text (a name or a path): flags and --set take it verbatim
  // Sets the field from a JSON value: Error(kInvalidArgument) saying what is wrong (a wrong type,
  // a value the field's type cannot hold), without the key's name (the caller adds it). The
  // range is check's, run by validate() once every key is read.
  std::function<void(TrainConfig&, const nlohmann::json&)> read;
  std::function<nlohmann::json(const TrainConfig&)> write;
  // Error(kInvalidArgument) "<path> must be <range>" when the field is out of its range (no-op
  // for keys without one: text, booleans, names, and kfac.* which KfacConfig::validate checks).
  std::function<void(const TrainConfig&)> check;

  ConfigKey&& described(std::string line) && {
    doc = std::move(line);
    return std::move(*this);
  }
  ConfigKey&& with_flag(std::string name) && {
    flag = std::move(name);
    return std::move(*this);
  }
};

// A mask region as preprocess.mask and an experiment spec's dataset "mask" take it: null (none: the
// env's HUD) or [x, y, width, height], each 0..4096; Error(kInvalidArgument) without the key's name.
[[nodiscard]] std::optional<emu::Rect> mask_from_json(const nlohmann::json& v);

// Every key, in the order of docs/training.md's table.
[[nodiscard]] const std::vector<ConfigKey>& config_keys();
// The key with this path, or null.
[[nodiscard]] const ConfigKey* find_config_key(std::string_view path);

}  // namespace xacktr::runtime::detail
