#include "xacktr/runtime/train_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

#include "testdata.h"
#include "xacktr/core/error.h"
#include "xacktr/kfac/config.h"

namespace xacktr::runtime {
namespace {

std::filesystem::path write_temp(const std::string& text) {
  static int counter = 0;
  auto path = std::filesystem::temp_directory_path() /
              ("xacktr_cfg_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".json");
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& text) {
  const auto path = write_temp(text);
  try {
    (void)load_train_config(path);
  } catch (const Error& e) {
    std::filesystem::remove(path);
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos);
    EXPECT_EQ(what.find(path.string(), what.find(path.string()) + 1), std::string::npos) << "file named twice";
    return e.what();
  }
  std::filesystem::remove(path);
  return "";
}

TEST(TrainConfig, DefaultsAreThePapers) {
  const TrainConfig c;
  EXPECT_EQ(c.num_envs, 32);
  EXPECT_EQ(c.rollout_steps, 20);
  EXPECT_FLOAT_EQ(c.gamma, 0.99F);
  EXPECT_FLOAT_EQ(c.kfac.learning_rate, 0.125F);
  EXPECT_FLOAT_EQ(c.entropy_coef, 0.001F);
  EXPECT_FLOAT_EQ(c.expert_coef, 1.0F);
  EXPECT_EQ(c.expert_batch, 256);
  EXPECT_EQ(c.frames_per_update(), 32 * 20 * 4);
  EXPECT_NO_THROW(c.validate());
}

TEST(TrainConfig, JsonRoundTripKeepsEveryField) {
  TrainConfig c;
  c.env = "maze:my-way-home";
  c.num_envs = 8;
  c.expert_advantage = ExpertAdvantage::kSimple;
  c.mode = TrainMode::kPipelined;
  c.kfac.kl_clip = 0.002F;
  c.kfac.stats_interval_updates = 2;
  c.kfac.stats_min_samples = 7;
  c.kfac.low_rank_a_rank = 128;
  c.kfac.low_rank_oversampling = 16;
  c.kfac.low_rank_power_iterations = 2;
  c.kfac.low_rank_warm_start = false;
  c.kfac.refresh_thread_nice = 3;
  c.preprocess.noop_max = 30;
  c.clip_rewards = true;
  const auto path = write_temp(train_config_json(c));
  const TrainConfig back = load_train_config(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.env, "maze:my-way-home");
  EXPECT_EQ(back.num_envs, 8);
  EXPECT_EQ(back.expert_advantage, ExpertAdvantage::kSimple);
  EXPECT_EQ(back.mode, TrainMode::kPipelined);
  EXPECT_FLOAT_EQ(back.kfac.kl_clip, 0.002F);
  EXPECT_EQ(back.kfac.stats_interval_updates, 2);
  EXPECT_EQ(back.kfac.stats_min_samples, 7);
  EXPECT_EQ(back.kfac.low_rank_a_rank, 128);
  EXPECT_EQ(back.kfac.low_rank_oversampling, 16);
  EXPECT_EQ(back.kfac.low_rank_power_iterations, 2);
  EXPECT_FALSE(back.kfac.low_rank_warm_start);
  EXPECT_EQ(back.kfac.refresh_thread_nice, 3);
  EXPECT_EQ(back.preprocess.noop_max, 30);
  EXPECT_TRUE(back.clip_rewards);
  EXPECT_EQ(train_config_json(back), train_config_json(c));
}

// A config.json written before a key existed (e.g. one without stats_min_samples) loads
// with that key's default and keeps every value it does hold.
// preprocess.mask: an explicit region instead of the env's HUD, written back as it was read.
TEST(TrainConfig, MaskRegionRoundTripsAndBadOnesAreRejected) {
  const auto path = write_temp(R"({"preprocess": {"mask": [0, 0, 256, 8]}})");
  const TrainConfig c = load_train_config(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(c.preprocess.mask.has_value());
  EXPECT_EQ(c.preprocess.mask->y, 0);
  EXPECT_EQ(c.preprocess.mask->width, 256);
  EXPECT_EQ(c.preprocess.mask->height, 8);
  const TrainConfig again = parse_train_config(train_config_json(c), "config.json");
  ASSERT_TRUE(again.preprocess.mask.has_value());
  EXPECT_EQ(again.preprocess.mask->height, 8);
  EXPECT_FALSE(TrainConfig{}.preprocess.mask.has_value());
  EXPECT_EQ(parse_train_config(train_config_json(TrainConfig{}), "config.json").preprocess.mask.has_value(), false);
  EXPECT_NE(error_of(R"({"preprocess": {"mask": [0, 0, 8]}})").find("preprocess: mask: must be null or"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"preprocess": {"mask": [0, -1, 8, 8]}})").find("values must be 0..4096"), std::string::npos);
  EXPECT_NE(error_of(R"({"preprocess": {"mask": "hud"}})").find("preprocess: mask: must be null or"),
            std::string::npos);
}

TEST(TrainConfig, OlderFileWithoutNewerKeysLoadsWithTheirDefaults) {
  const auto path = write_temp(R"({"num_envs": 8, "kfac": {"stats_sample_fraction": 0.125, "damping": 0.02}})");
  const TrainConfig c = load_train_config(path);
  std::filesystem::remove(path);
  EXPECT_EQ(c.num_envs, 8);
  EXPECT_FLOAT_EQ(c.kfac.stats_sample_fraction, 0.125F);
  EXPECT_FLOAT_EQ(c.kfac.damping, 0.02F);
  EXPECT_EQ(c.kfac.stats_min_samples, kfac::KfacConfig{}.stats_min_samples);
  EXPECT_EQ(kfac::statistics_sample_count(c.num_envs * c.rollout_steps, c.kfac), 32);  // 20 of 160, raised
}

TEST(TrainConfig, BadFilesAreRejectedWithTheFileAndTheProblem) {
  EXPECT_NE(error_of("{ not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_of(R"({"num_envz": 3})").find("unknown key 'num_envz'"), std::string::npos);
  EXPECT_NE(error_of(R"({"kfac": {"lr": 1}})").find("kfac: unknown key 'lr'"), std::string::npos);
  EXPECT_NE(error_of(R"({"num_envs": "many"})").find("num_envs: must be an integer, got \"many\""), std::string::npos);
  EXPECT_NE(error_of(R"({"num_envs": 0})").find("num_envs"), std::string::npos);
  EXPECT_NE(error_of(R"({"expert_advantage": "best"})").find("expert advantage"), std::string::npos);
  EXPECT_NE(error_of(R"([1, 2])").find("JSON object"), std::string::npos);
}

// Numbers are checked for their JSON type and the field's range, naming the key: nothing wraps,
// truncates or overflows into a value that trains.
TEST(TrainConfig, NumbersThatDoNotFitTheirFieldAreRejectedNamingTheKey) {
  EXPECT_NE(error_of(R"({"num_envs": 4294967312})").find("num_envs: out of range, got 4294967312"), std::string::npos);
  EXPECT_NE(error_of(R"({"num_envs": 16.5})").find("num_envs: must be an integer, got 16.5"), std::string::npos);
  EXPECT_NE(error_of(R"({"seed": -1})").find("seed: must not be negative, got -1"), std::string::npos);
  EXPECT_NE(error_of(R"({"gamma": 1e300})").find("gamma: out of range"), std::string::npos);
  EXPECT_NE(error_of(R"({"gamma": 1e400})").find("not valid JSON"), std::string::npos) << "no double holds it";
  EXPECT_NE(error_of(R"({"kfac": {"damping": true}})").find("kfac: damping: must be a number"), std::string::npos);
  EXPECT_NE(error_of(R"({"preprocess": {"frame_stack": 0}})").find("preprocess.frame_stack must be 1..64"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"preprocess": {"width": 0}})").find("preprocess.width and height"), std::string::npos);
  EXPECT_NE(error_of(R"({"rmsprop": {"alpha": 1.5}})").find("rmsprop.alpha must be in [0, 1)"), std::string::npos);
  EXPECT_NE(error_of(R"({"optimizer": "adam"})").find("optimizer: optimizer must be"), std::string::npos);
  EXPECT_EQ(error_of(R"({"num_envs": 16, "seed": 18446744073709551615, "gamma": 0.5})"), "");
}

TEST(TrainConfig, AnyKeyIsSetFromKeyEqualsValue) {
  TrainConfig c = set_train_config_key({}, "kfac.kl_clip=0.01");
  c = set_train_config_key(c, "preprocess.frame_stack=2");
  c = set_train_config_key(c, "env=maze:my-way-home");  // not JSON: the text itself
  c = set_train_config_key(c, "mode=pipelined");
  c = set_train_config_key(c, "clip_rewards=true");
  c = set_train_config_key(c, "expert=\"data/e.xexp\"");  // JSON text
  EXPECT_FLOAT_EQ(c.kfac.kl_clip, 0.01F);
  EXPECT_EQ(c.preprocess.frame_stack, 2);
  EXPECT_EQ(c.env, "maze:my-way-home");
  EXPECT_EQ(c.mode, TrainMode::kPipelined);
  EXPECT_TRUE(c.clip_rewards);
  EXPECT_EQ(c.expert_path, "data/e.xexp");
  auto error_of_set = [](const std::string& assignment) {
    try {
      (void)set_train_config_key({}, assignment);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of_set("nosuch=1").find("--set nosuch=1: unknown key 'nosuch'"), std::string::npos);
  EXPECT_NE(error_of_set("kfac=1").find("unknown key 'kfac'"), std::string::npos) << "a group is not a key";
  EXPECT_NE(error_of_set("num_envs=many").find("--set num_envs=many: must be an integer"), std::string::npos);
  EXPECT_NE(error_of_set("num_envs").find("expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(error_of_set("seed=-1").find("must not be negative"), std::string::npos);
}

// docs/training.md's configuration table is the schema's (train_config_table(), what
// `xacktr train --list-keys` prints), byte for byte: the table cannot fall behind the code.
TEST(TrainConfig, TheDocumentedTableIsTheSchemas) {
  std::ifstream doc(testing::source_dir() / "docs" / "training.md");
  ASSERT_TRUE(doc) << "docs/training.md";
  std::string table;
  bool in_table = false;
  for (std::string line; std::getline(doc, line);) {
    if (in_table && line.empty()) break;
    if (in_table) table += line + "\n";
    if (line == "<!-- xacktr train --list-keys -->") in_table = true;
  }
  ASSERT_TRUE(in_table) << "no generated table in docs/training.md";
  EXPECT_EQ(table, train_config_table()) << "regenerate it with xacktr train --list-keys";
}

// Every key has its one line; flags are unique; the defaults are TrainConfig's.
TEST(TrainConfig, EveryKeyIsDescribedAndFlagsAreUnique) {
  std::set<std::string> flags;
  for (const TrainConfigKeyInfo& k : train_config_schema()) {
    EXPECT_FALSE(k.doc.empty()) << k.path;
    if (!k.flag.empty()) {
      EXPECT_TRUE(flags.insert(k.flag).second) << k.flag;
    }
  }
  EXPECT_TRUE(flags.contains("envs"));
  const auto schema = train_config_schema();
  const auto envs = std::find_if(schema.begin(), schema.end(), [](const auto& k) { return k.path == "num_envs"; });
  ASSERT_NE(envs, schema.end());
  EXPECT_EQ(envs->default_value, "32");
  EXPECT_EQ(envs->range, "1..4096");
  EXPECT_EQ(envs->flag, "envs");
}

// Frame counts as users write them, from a flag, --set or a file; range errors give the value.
TEST(TrainConfig, FrameCountsTakeSuffixesAndRangeErrorsNameTheValue) {
  EXPECT_EQ(parse_frame_count("5M"), 5000000);
  EXPECT_EQ(parse_frame_count("1.5k"), 1500);
  EXPECT_EQ(parse_frame_count("1000000"), 1000000);
  EXPECT_THROW((void)parse_frame_count("5X"), Error);
  EXPECT_THROW((void)parse_frame_count("0"), Error);
  EXPECT_THROW((void)parse_frame_count("lots"), Error);
  EXPECT_EQ(parse_train_config(R"({"total_frames": "10M"})", "test").total_frames, 10000000);
  EXPECT_EQ(set_train_config_key({}, "total_frames=200k").total_frames, 200000);
  EXPECT_EQ(set_train_config_key({}, "out=123").out_dir, "123");  // text keys take the text verbatim
  TrainConfig c;
  c.num_envs = 0;
  try {
    c.validate();
    FAIL() << "num_envs 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("num_envs must be 1..4096, got 0"), std::string::npos) << e.what();
  }
  // Float fields are written as the shortest decimal that reads back the same.
  EXPECT_NE(train_config_json({}).find("\"gamma\": 0.99,"), std::string::npos);
  EXPECT_EQ(parse_train_config(train_config_json({}), "round trip").gamma, TrainConfig{}.gamma);
}

TEST(TrainConfig, ThreadCountsAreAutoByDefaultAndFollowTheCores) {
  const TrainConfig defaults;
  EXPECT_EQ(defaults.nn_threads, kAutoThreads);
  EXPECT_NE(train_config_json(defaults).find("\"nn_threads\": \"auto\""), std::string::npos);
  EXPECT_EQ(parse_train_config(train_config_json(defaults), "round trip").actor_threads, kAutoThreads);
  EXPECT_EQ(resolve_threads(defaults, 2).nn_threads, 2);
  EXPECT_EQ(resolve_threads(defaults, 2).actor_threads, 1);
  EXPECT_EQ(resolve_threads(defaults, 64).nn_threads, 8);
  EXPECT_EQ(resolve_threads(defaults, 64).actor_threads, 8);
  EXPECT_EQ(resolve_threads(parse_train_config(R"({"nn_threads": 3, "actor_threads": 0})", "explicit"), 64).nn_threads,
            3);
  EXPECT_EQ(resolve_threads(parse_train_config(R"({"actor_threads": 0})", "explicit"), 64).actor_threads, 0);
  EXPECT_NE(error_of(R"({"nn_threads": "many"})").find("nn_threads: must be an integer or \"auto\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"nn_threads": 300})").find("nn_threads must be 0..256 or \"auto\""), std::string::npos);
}

TEST(TrainConfig, TextIsReadLikeAFileNamingItsSource) {
  const TrainConfig c = parse_train_config(R"({"num_envs": 8, "kfac": {"kl_clip": 0.01}})", "inline");
  EXPECT_EQ(c.num_envs, 8);
  EXPECT_FLOAT_EQ(c.kfac.kl_clip, 0.01F);
  try {
    (void)parse_train_config(R"({"num_envs": -3})", "from-the-spec");
    FAIL() << "accepted num_envs -3";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("from-the-spec"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace xacktr::runtime
