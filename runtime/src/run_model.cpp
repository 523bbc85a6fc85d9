#include "xacktr/runtime/run_model.h"

#include <nlohmann/json.hpp>

#include "train_checkpoint.h"
#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/hash.h"
#include "xacktr/emu/registry.h"
#include "xacktr/nn/checkpoint.h"
#include "xacktr/runtime/training_log.h"

namespace xacktr::runtime {
namespace {

using json = nlohmann::json;

constexpr const char* kPolicyFile = "policy.xckpt";
constexpr const char* kEnvSection = "env";

std::unique_ptr<emu::Env> probe_env(const TrainConfig& config) {
  return emu::make_preprocessed(emu::make_env(config.env), config.preprocess);
}

std::vector<std::uint8_t> env_section(const std::string& env, std::uint64_t content_hash) {
  std::vector<std::uint8_t> bytes;
  bytes.reserve(sizeof(std::uint32_t) + env.size() + sizeof content_hash);
  ByteWriter w(bytes);
  w.put_string(env);
  w.put(content_hash);
  return bytes;
}

// The parameters of a model folder, after checking the network and the game they belong to.
std::vector<float> load_model_params(const std::filesystem::path& path, const TrainConfig& config,
                                     const nn::Architecture& arch, std::uint64_t content_hash) {
  const nn::Checkpoint ckpt = nn::read_checkpoint(path);
  if (ckpt.architecture.hash() != arch.hash()) {
    throw_bad_input(path.string(), "its network (" + ckpt.architecture.describe() +
                                       ") does not match config.json's env and settings (" + arch.describe() + ")");
  }
  const nn::CheckpointSection* section = ckpt.find(kEnvSection);
  if (section == nullptr) throw_bad_input(path.string(), "no 'env' section (not a model written by xacktr export)");
  ByteReader r(section->bytes, path.string() + " (env section)");
  const std::string env = r.get_string(256);
  const auto trained_on = r.get<std::uint64_t>();
  r.expect_end();
  if (env != config.env) throw_bad_input(path.string(), "trained on " + env + ", config.json says " + config.env);
  if (trained_on != content_hash) {
    throw_bad_input(path.string(), "trained on " + env + " content " + hex64(trained_on) + ", and " + env +
                                       " is now content " + hex64(content_hash) +
                                       " (the level or cartridge changed since): its scores would not be this game's");
  }
  return ckpt.params;
}

json model_manifest(const std::filesystem::path& run_dir, const RunModel& model, std::uint64_t content_hash) {
  const auto rows = read_progress_csv(run_dir / "progress.csv");
  const auto params =
      std::span(reinterpret_cast<const std::uint8_t*>(model.params.data()), model.params.size() * sizeof(float));
  json j = {{"env", model.config.env},
            {"content_hash", hex64(content_hash)},
            {"architecture", model.architecture.describe()},
            {"architecture_hash", hex64(model.architecture.hash())},
            {"parameters", model.params.size()},
            {"parameters_hash", hex64(hash64(params))},
            {"seed", model.config.seed},
            {"updates", rows.empty() ? 0 : rows.back().update},
            {"frames", rows.empty() ? 0 : rows.back().frames},
            {"source_run", std::filesystem::absolute(run_dir).lexically_normal().string()}};
  if (std::filesystem::exists(run_dir / "final_eval.json")) {
    j["final_eval"] = json::parse(read_text_file(run_dir / "final_eval.json"), nullptr, false);
  }
  return j;
}

}  // namespace

nn::Architecture run_architecture(const emu::Env& probe, const TrainConfig& config) {
  const auto& frame = probe.spec().frame;
  nn::Architecture arch = nn::Architecture::paper(static_cast<int>(probe.spec().action_names.size()));
  arch.in_channels = frame.channels;
  arch.in_height = frame.height;
  arch.in_width = frame.width;
  arch.fc_units = config.fc_units;
  return arch;
}

RunModel load_run_model(const std::filesystem::path& dir) {
  RunModel model;
  model.config = load_train_config(dir / "config.json");
  const auto probe = probe_env(model.config);
  model.architecture = run_architecture(*probe, model.config);
  if (std::filesystem::exists(dir / kPolicyFile)) {
    model.params = load_model_params(dir / kPolicyFile, model.config, model.architecture, probe->content_hash());
  } else {
    const nn::Network net(model.architecture);
    model.params = detail::load_run_params(dir / "checkpoint.xckpt", model.architecture, net.params().size());
  }
  return model;
}

void export_run_model(const std::filesystem::path& run_dir, const std::filesystem::path& out_dir) {
  if (std::filesystem::exists(out_dir) && std::filesystem::equivalent(run_dir, out_dir)) {
    throw_invalid_argument("export: the model folder must not be the run folder");
  }
  if (std::filesystem::exists(run_dir / kPolicyFile)) {
    throw_invalid_argument(run_dir.string() + " is a model folder already, not a run folder");
  }
  const RunModel model = load_run_model(run_dir);
  const std::uint64_t content_hash = probe_env(model.config)->content_hash();
  nn::Network net(model.architecture);
  net.set_params(model.params);
  std::filesystem::create_directories(out_dir);
  const std::vector<nn::CheckpointSection> sections = {{kEnvSection, env_section(model.config.env, content_hash)}};
  nn::save_checkpoint(out_dir / kPolicyFile, net, sections);
  write_text_file_atomic(out_dir / "config.json", read_text_file(run_dir / "config.json"));
  write_text_file_atomic(out_dir / "model.json", model_manifest(run_dir, model, content_hash).dump(2) + "\n");
}

}  // namespace xacktr::runtime
