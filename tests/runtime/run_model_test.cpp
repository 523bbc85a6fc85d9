#include "xacktr/runtime/run_model.h"

#include <gtest/gtest.h>

#include "trainer_fixtures.h"
#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/nn/checkpoint.h"
#include "xacktr/runtime/trainer.h"

namespace xacktr::runtime {
namespace {

namespace fs = std::filesystem;

// One update of the paper's network on the real very-sparse maze (the registry's env: a model
// folder re-makes its env by name).
fs::path trained_run(const std::string& name) {
  TrainConfig c = small_config(name, 1);
  c.env = "maze:my-way-home-very-sparse";
  c.num_envs = 2;
  c.total_frames = c.frames_per_update();
  Trainer trainer(c);
  (void)trainer.run();
  return c.out_dir;
}

std::string load_error(const fs::path& dir) {
  try {
    (void)load_run_model(dir);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput) << e.what();
    return e.what();
  }
  return "";
}

// Rewrites the model's policy.xckpt from its run's parameters, with `sections` instead of its own.
void rewrite_policy(const fs::path& run, const fs::path& model, const std::vector<nn::CheckpointSection>& sections) {
  const RunModel m = load_run_model(run);
  nn::Network net(m.architecture);
  net.set_params(m.params);
  nn::save_checkpoint(model / "policy.xckpt", net, sections);
}

nn::CheckpointSection env_section(const std::string& env, std::uint64_t hash) {
  nn::CheckpointSection s{.name = "env"};
  s.bytes.reserve(sizeof(std::uint32_t) + env.size() + sizeof hash);
  ByteWriter w(s.bytes);
  w.put_string(env);
  w.put(hash);
  return s;
}

TEST(RunModel, AnExportedModelHoldsTheRunsPolicyInAFewMegabytes) {
  const fs::path run = trained_run("model_export");
  const fs::path model = run.string() + "-model";
  export_run_model(run, model);
  const RunModel from_run = load_run_model(run);
  const RunModel from_model = load_run_model(model);
  EXPECT_EQ(from_model.params, from_run.params);
  EXPECT_EQ(from_model.architecture.hash(), from_run.architecture.hash());
  EXPECT_EQ(from_model.config.env, "maze:my-way-home-very-sparse");
  EXPECT_LT(fs::file_size(model / "policy.xckpt"), fs::file_size(run / "checkpoint.xckpt"));
  const std::string manifest = read_text_file(model / "model.json");
  EXPECT_NE(manifest.find("\"updates\": 1"), std::string::npos) << manifest;
  EXPECT_NE(manifest.find("\"content_hash\""), std::string::npos) << manifest;
  EXPECT_EQ(read_text_file(model / "config.json"), read_text_file(run / "config.json"));

  // Neither the run folder itself nor a model folder can be exported (again).
  EXPECT_THROW(export_run_model(run, run), Error);
  EXPECT_THROW(export_run_model(model, run.string() + "-again"), Error);
  fs::remove_all(run);
  fs::remove_all(model);
}

TEST(RunModel, RefusesAModelOfAnotherGameContentOrNetwork) {
  const fs::path run = trained_run("model_refuse");
  const fs::path model = run.string() + "-model";
  export_run_model(run, model);
  const RunModel m = load_run_model(model);
  const auto probe = emu::make_preprocessed(emu::make_env(m.config.env), m.config.preprocess);
  const std::uint64_t hash = probe->content_hash();

  rewrite_policy(run, model, {env_section(m.config.env, hash ^ 1U)});
  EXPECT_NE(load_error(model).find("changed since"), std::string::npos);
  rewrite_policy(run, model, {env_section("maze:my-way-home", hash)});
  EXPECT_NE(load_error(model).find("config.json says maze:my-way-home-very-sparse"), std::string::npos);
  rewrite_policy(run, model, {});
  EXPECT_NE(load_error(model).find("no 'env' section"), std::string::npos);

  // Another network than config.json describes.
  rewrite_policy(run, model, {env_section(m.config.env, hash)});
  (void)load_run_model(model);
  TrainConfig wider = m.config;
  wider.fc_units = m.config.fc_units * 2;
  write_text_file_atomic(model / "config.json", train_config_json(wider));
  EXPECT_NE(load_error(model).find("does not match config.json"), std::string::npos);
  fs::remove_all(run);
  fs::remove_all(model);
}

}  // namespace
}  // namespace xacktr::runtime
