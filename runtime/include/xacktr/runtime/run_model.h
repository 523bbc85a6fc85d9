// Trained policies outside the trainer: the network of a run folder, and shipped models.
//
// A run folder (`xacktr train --out DIR`) holds config.json and checkpoint.xckpt (the whole run
// state, tens of MB). A model folder (`xacktr export RUN_DIR --out DIR`, as in models/) holds
// what evaluating needs, a few MB:
//   config.json   the run's training config, verbatim (its paths are the training machine's)
//   policy.xckpt  an nn checkpoint (nn/checkpoint.h) of the final parameters, with a section
//                 "env": string env name, u64 content hash of the game it was trained on
//   model.json    provenance for people: source run, frames, updates, seed, hashes
// Both load with load_run_model; a model whose game has changed since (another content hash)
// is refused, so nobody evaluates a policy on a game it never saw without knowing.
#pragma once

#include <filesystem>
#include <vector>

#include "xacktr/emu/env.h"
#include "xacktr/nn/architecture.h"
#include "xacktr/runtime/train_config.h"

namespace xacktr::runtime {

// The paper's network on `probe`'s (preprocessed) observations: frame_stack planes of height x
// width, config.fc_units hidden units, one logit per action.
[[nodiscard]] nn::Architecture run_architecture(const emu::Env& probe, const TrainConfig& config);

struct RunModel {
  TrainConfig config;
  nn::Architecture architecture;
  std::vector<float> params;
};

// A run folder or a model folder (told apart by policy.xckpt). Error(kBadInput/kIo) naming the
// file when the folder has no usable config or parameters, or (model folder) when the env's
// content hash is no longer the one the model was trained on.
[[nodiscard]] RunModel load_run_model(const std::filesystem::path& dir);

// Writes the model folder of the run folder `run_dir` into `out_dir` (created; existing files
// replaced atomically). Error(kInvalidArgument) when out_dir is run_dir.
void export_run_model(const std::filesystem::path& run_dir, const std::filesystem::path& out_dir);

}  // namespace xacktr::runtime
