// The first-order optimizers train through the Trainer, and a run checkpointed half way resumes
// bit for bit (K-FAC's: trainer_test.cpp); a checkpoint refuses to resume under another optimizer,
// naming both.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "trainer_fixtures.h"
#include "xacktr/core/error.h"

namespace xacktr::runtime {
namespace {

TEST(TrainerOptimizers, FirstOrderOptimizersResumeBitForBit) {
  for (const OptimizerKind kind : {OptimizerKind::kSgd, OptimizerKind::kRmsprop}) {
    const std::string name = to_string(kind);
    SCOPED_TRACE(name);
    auto straight_config = small_config("opt-straight-" + name, kUpdates);
    straight_config.optimizer = kind;
    const auto straight = train(straight_config, true);
    auto first = small_config("opt-resumed-" + name, kUpdates / 2);
    first.optimizer = kind;
    const auto half = train(first, true);
    EXPECT_FALSE(half == straight);
    auto second = small_config("opt-resumed-second-" + name, kUpdates);
    second.optimizer = kind;
    second.out_dir = first.out_dir;
    EXPECT_TRUE(train(second, true, /*resume=*/true) == straight);
    std::filesystem::remove_all(straight_config.out_dir);
    std::filesystem::remove_all(first.out_dir);
  }
}

TEST(TrainerOptimizers, ResumeUnderAnotherOptimizerIsRefused) {
  auto first = small_config("opt-mismatch", 2);
  first.optimizer = OptimizerKind::kRmsprop;
  (void)train(first, false);
  auto second = small_config("opt-mismatch-second", 4);
  second.out_dir = first.out_dir;  // kfac
  try {
    Trainer t(second, fake_hooks(false), /*resume=*/true);
    ADD_FAILURE() << "resumed";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    const std::string what = e.what();
    EXPECT_NE(what.find("checkpoint.xckpt"), std::string::npos) << what;
    EXPECT_NE(what.find("'rmsprop'"), std::string::npos) << what;
    EXPECT_NE(what.find("'kfac'"), std::string::npos) << what;
  }
  std::filesystem::remove_all(first.out_dir);
}

// Behavioural cloning (a2c_coef 0): the update's gradient is the expert term alone, so with no
// expert batch nothing moves (the optimizer sees a zero gradient); with one, parameters change.
TEST(TrainerOptimizers, ZeroA2cCoefficientLeavesOnlyTheExpertGradient) {
  for (const bool with_expert : {false, true}) {
    auto c = small_config(with_expert ? "bc-expert" : "bc-none", 2);
    c.a2c_coef = 0.0F;
    c.optimizer = OptimizerKind::kSgd;
    Trainer start(c, fake_hooks(with_expert));
    const std::vector<float> initial(start.params().begin(), start.params().end());
    const auto trained = train(c, with_expert);
    EXPECT_EQ(trained == initial, !with_expert);
    std::filesystem::remove_all(c.out_dir);
  }
}

}  // namespace
}  // namespace xacktr::runtime
