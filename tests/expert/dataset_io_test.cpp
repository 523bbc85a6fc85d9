#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>

#include "expert_fixtures.h"
#include "testdata.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/format_header.h"
#include "xacktr/core/hash.h"
#include "xacktr/expert/dataset_io.h"

namespace xacktr::expert {
namespace {

using testing::fake_meta;
using testing::record_fake;

ExpertDataset small_dataset() { return record_fake(fake_meta(), 3, {20, 7, 60}); }

// Expects Error(kBadInput) whose message contains every fragment.
template <typename F>
void expect_bad_input(F&& f, std::initializer_list<std::string> fragments) {
  try {
    f();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput) << e.what();
    for (const auto& fragment : fragments)
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(ExpertDatasetIo, EncodeDecodeRoundTripIsExact) {
  const ExpertDataset d = small_dataset();
  ASSERT_EQ(d.trajectories.size(), 3U);
  EXPECT_EQ(d.trajectories[0].steps(), 20U);
  EXPECT_EQ(d.trajectories[1].steps(), 7U);
  EXPECT_EQ(d.trajectories[2].steps(), 50U);  // the episode ends at 50 steps
  EXPECT_TRUE(d.trajectories[2].ended_terminal());
  EXPECT_FALSE(d.trajectories[0].ended_terminal());
  const auto bytes = encode_dataset(d);
  const ExpertDataset back = decode_dataset(bytes, "mem.xexp");
  EXPECT_TRUE(back == d);
  EXPECT_EQ(encode_dataset(back), bytes);
}

TEST(ExpertDatasetIo, FileAndFolderRoundTrip) {
  const auto dir = testing::fresh_temp_dir("expert_folder");
  const ExpertDataset d = small_dataset();
  write_dataset(dir / "a.xexp", d);
  EXPECT_TRUE(read_dataset(dir / "a.xexp") == d);
  ExpertDataset second = record_fake(fake_meta(), 2, {5});
  write_dataset(dir / "b.xexp", second);
  std::filesystem::create_directories(dir / "ignored.d");
  const ExpertDataset merged = read_dataset(dir);
  ASSERT_EQ(merged.trajectories.size(), 5U);
  EXPECT_TRUE(merged.trajectories[3] == second.trajectories[0]);
  // A file of another set-up in the folder is named in the error.
  write_dataset(dir / "c.xexp", record_fake(fake_meta(testing::small_config(), 160), 1, {5}));
  expect_bad_input([&] { (void)read_dataset(dir); }, {"c.xexp", "differs"});
  std::filesystem::remove_all(dir);
}

TEST(ExpertDatasetIo, EveryTruncationIsRejectedNamingTheFile) {
  const auto bytes = encode_dataset(small_dataset());
  ASSERT_GT(bytes.size(), 200U);
  for (std::size_t n = 0; n < bytes.size(); n += (n < 300 ? 1 : 13)) {
    const std::span<const std::uint8_t> cut(bytes.data(), n);
    expect_bad_input([&] { (void)decode_dataset(cut, "cut.xexp"); }, {"cut.xexp"});
  }
}

TEST(ExpertDatasetIo, FlippedBytesAndTrailingGarbageAreRejected) {
  const auto bytes = encode_dataset(small_dataset());
  for (std::size_t at = 0; at < bytes.size(); at += 11) {
    auto damaged = bytes;
    damaged[at] ^= 0x01U;
    expect_bad_input([&] { (void)decode_dataset(damaged, "flip.xexp"); }, {"flip.xexp"});
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "flip at byte " << at;
      return;
    }
  }
  auto longer = bytes;
  longer.push_back(0);
  expect_bad_input([&] { (void)decode_dataset(longer, "long.xexp"); }, {"long.xexp"});
}

TEST(ExpertDatasetIo, WrongEnvOrContentHashIsRejected) {
  const auto dir = testing::fresh_temp_dir("expert_expect");
  const ExpertDataset d = small_dataset();
  write_dataset(dir / "d.xexp", d);
  DatasetExpectation wrong_hash;
  wrong_hash.content_hash = d.meta.content_hash + 1;
  expect_bad_input([&] { (void)read_dataset(dir / "d.xexp", wrong_hash); }, {"d.xexp", "content"});
  DatasetExpectation wrong_env;
  wrong_env.env_name = "maze:my-way-home";
  expect_bad_input([&] { (void)read_dataset(dir / "d.xexp", wrong_env); },
                   {"d.xexp", "fake:pattern", "maze:my-way-home"});
  DatasetExpectation right{d.meta.env_name, d.meta.content_hash};
  EXPECT_NO_THROW((void)read_dataset(dir / "d.xexp", right));
  std::filesystem::remove_all(dir);
}

// The mask rectangle is stored whether or not there is a mask; without the mask flag it must be
// zero, else the file is damaged (a fuzzer finding: fuzz/regressions/fuzz_expert_dataset/).
TEST(ExpertDatasetIo, AMaskRectangleWithoutTheMaskFlagIsRejected) {
  const ExpertDataset d = small_dataset();
  ASSERT_FALSE(d.meta.preprocess.mask.has_value());
  std::vector<std::uint8_t> bytes = encode_dataset(d);
  // Payload: env name, options (key, value strings), then the preprocess fields up to the rect.
  std::size_t at = kFormatHeaderSize + 4 + d.meta.env_name.size() + 4;
  for (const auto& [key, value] : d.meta.env_options) at += 4 + key.size() + 4 + value.size();
  at += 4 + 1 + 8 + 4 + 1 + 4 + 1 + 1;  // frame_skip .. mask_hud
  ASSERT_EQ(bytes[at], 0) << "the mask flag";
  bytes[at + 1 + 8] = 3;  // the rect's width
  const std::uint64_t sum = hash64(std::span(bytes).subspan(kFormatHeaderSize));
  std::memcpy(bytes.data() + 32, &sum, sizeof sum);
  expect_bad_input([&] { (void)decode_dataset(bytes, "masked.xexp"); },
                   {"masked.xexp", "a mask rectangle while the mask flag is off"});
}

// An index entry's total reward must be its trajectory's bit for bit: -0.0 for a trajectory that
// scored 0 compared equal, was accepted, and did not encode back to the file (fuzz_expert_dataset).
TEST(ExpertDatasetIo, ANegativeZeroTotalRewardInTheIndexIsRejected) {
  ExpertDataset d = small_dataset();
  std::fill(d.trajectories[0].rewards.begin(), d.trajectories[0].rewards.end(), 0.0F);
  std::vector<std::uint8_t> bytes = encode_dataset(d);
  // The index entry: ... seed (u64), total reward (f64), found by the seed followed by +0.0.
  std::uint8_t pattern[16] = {};
  std::memcpy(pattern, &d.trajectories[0].seed, 8);
  const auto it = std::search(bytes.begin() + kFormatHeaderSize, bytes.end(), pattern, pattern + 16);
  ASSERT_NE(it, bytes.end());
  *(it + 15) = 0x80;  // the sign bit of the total: -0.0
  const std::uint64_t sum = hash64(std::span(bytes).subspan(kFormatHeaderSize));
  std::memcpy(bytes.data() + 32, &sum, sizeof sum);
  expect_bad_input([&] { (void)decode_dataset(bytes, "zero.xexp"); },
                   {"zero.xexp", "index entry 0 does not match its trajectory"});
}

TEST(ExpertDatasetIo, MissingFileIsAnIoError) {
  try {
    (void)read_dataset("/nonexistent/x.xexp");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.xexp"), std::string::npos);
  }
}

TEST(ExpertDatasetIo, InconsistentDatasetsAreNotWritten) {
  ExpertDataset d = small_dataset();
  d.trajectories[0].actions[3] = 9;  // only 4 actions
  EXPECT_THROW((void)encode_dataset(d), Error);
  d = small_dataset();
  d.trajectories[1].core_snapshots.pop_back();
  EXPECT_THROW((void)encode_dataset(d), Error);
  d = small_dataset();
  d.trajectories[0].flags[2] = kStepTerminal;  // terminal before the end
  EXPECT_THROW((void)encode_dataset(d), Error);
}

}  // namespace
}  // namespace xacktr::expert
