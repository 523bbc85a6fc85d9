// MilestoneLog (milestones.csv): one row per milestone, written when it is first reached; a resume
// drops the rows above its checkpoint's update and keeps the others as reached; damaged files are
// rejected naming file and line.
#include "xacktr/runtime/milestone_log.h"
#include "testdata.h"

#include <gtest/gtest.h>

#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"

namespace xacktr::runtime {
namespace {

const std::vector<std::string> kNames = {"key", "door", "jewel"};

TEST(MilestoneLog, RecordsEachMilestoneOnceInBitOrder) {
  const auto dir = testing::fresh_temp_dir("milestones_once");
  MilestoneLog log(dir, kNames);
  EXPECT_EQ(log.reached(), 0U);
  EXPECT_TRUE(log.record(0, 1, 80, 1, 0).empty());
  const auto first = log.record(0b101, 3, 400, 7, 200);  // key and jewel in one episode
  ASSERT_EQ(first.size(), 2U);
  EXPECT_EQ(first[0], (MilestoneRow{3, 400, 7, "key", 200}));
  EXPECT_EQ(first[1], (MilestoneRow{3, 400, 7, "jewel", 200}));
  EXPECT_TRUE(log.record(0b101, 4, 480, 8, 300).empty()) << "reached before";
  const auto door = log.record(0b111, 9, 1200, 20, 700);
  ASSERT_EQ(door.size(), 1U);
  EXPECT_EQ(door[0].milestone, "door");
  EXPECT_EQ(log.reached(), 0b111U);
  const auto rows = read_milestones_csv(dir / "milestones.csv");
  ASSERT_EQ(rows.size(), 3U);
  EXPECT_EQ(rows[0], first[0]);
  EXPECT_EQ(rows[1], first[1]);
  EXPECT_EQ(rows[2], door[0]);
  EXPECT_EQ(read_text_file(dir / "milestones.csv").substr(0, milestones_csv_header().size() + 1),
            milestones_csv_header() + "\n");
  std::filesystem::remove_all(dir);
}

TEST(MilestoneLog, AResumeDropsRowsAfterItsCheckpointAndKeepsTheRest) {
  const auto dir = testing::fresh_temp_dir("milestones_resume");
  {
    MilestoneLog log(dir, kNames);
    (void)log.record(0b001, 3, 400, 7, 100);
    (void)log.record(0b010, 12, 1500, 30, 400);
  }
  MilestoneLog resumed(dir, kNames, /*keep_through_update=*/10);
  EXPECT_EQ(resumed.reached(), 0b001U) << "the door came after update 10: not reached yet";
  ASSERT_EQ(read_milestones_csv(dir / "milestones.csv").size(), 1U);
  EXPECT_TRUE(resumed.record(0b001, 11, 1400, 29, 100).empty());
  const auto door = resumed.record(0b010, 12, 1500, 30, 400);
  ASSERT_EQ(door.size(), 1U);
  const auto rows = read_milestones_csv(dir / "milestones.csv");
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[1], door[0]);
  std::filesystem::remove_all(dir);
}

TEST(MilestoneLog, DamagedFilesAreRejectedNamingFileAndLine) {
  const auto dir = testing::fresh_temp_dir("milestones_damaged");
  const auto path = dir / "milestones.csv";
  EXPECT_TRUE(read_milestones_csv(path).empty()) << "no file: no rows";
  const auto expect_rejected = [&](const std::string& text, const std::string& where) {
    write_text_file_atomic(path, text);
    try {
      MilestoneLog log(dir, kNames);
      FAIL() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
      EXPECT_NE(std::string(e.what()).find(path.string() + ":" + where), std::string::npos) << e.what();
    }
    EXPECT_EQ(read_text_file(path), text) << "a rejected file is left as it was";
  };
  const std::string header = milestones_csv_header() + "\n";
  expect_rejected("update,frames\n", "1");
  expect_rejected(header + "3,400,7,key,100\n3,400,x,door,1\n", "3");
  expect_rejected(header + "3,400,7,Key!,100\n", "2");
  expect_rejected(header + "-3,400,7,key,100\n", "2");
  expect_rejected(header + "3,400,7,key,100,5\n", "2");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xacktr::runtime
