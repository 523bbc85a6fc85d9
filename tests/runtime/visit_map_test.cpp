#include "xacktr/runtime/visit_map.h"

#include <gtest/gtest.h>

#include "xacktr/emu/registry.h"

namespace xacktr::runtime {
namespace {

constexpr int kCell = kVisitMapCellPixels;

// The colour at the middle of the lower half of a room box (below the labels' text lines).
cv::Vec3b box_colour(const cv::Mat& img, int row, int col) {
  return img.at<cv::Vec3b>(kVisitMapTitlePixels + row * kCell + kCell - 12, col * kCell + kCell - 12);
}

bool is_grey(const cv::Vec3b& c) { return c[0] == 225 && c[1] == 225 && c[2] == 225; }
bool is_white(const cv::Vec3b& c) { return c[0] == 255 && c[1] == 255 && c[2] == 255; }
bool is_green(const cv::Vec3b& c) { return c[1] > c[0] + 20 && c[1] > c[2] + 20; }

TEST(VisitMap, MontezumaLikeRoomsSitInTheirPyramid) {
  // The env's own map (EnvSpec::room_map; its neighbours are checked in tests/emu).
  const auto room_map = emu::make_env("cart:montezuma-like")->spec().room_map;
  ASSERT_EQ(room_map.size(), 12U);
  EXPECT_TRUE(emu::make_env("maze:my-way-home")->spec().room_map.empty());

  // Two of four episodes entered rooms 1 and 5, all four room 1.
  const cv::Mat img = draw_visit_map({{1, 4}, {5, 2}}, 4, room_map);
  EXPECT_EQ(img.cols, 5 * kCell);
  EXPECT_EQ(img.rows, kVisitMapTitlePixels + 3 * kCell);
  const cv::Vec3b all = box_colour(img, 0, 2);   // room 1
  const cv::Vec3b half = box_colour(img, 1, 2);  // room 5
  EXPECT_TRUE(is_green(all));
  EXPECT_TRUE(is_green(half));
  EXPECT_LT(all[0], half[0]) << "more episodes, deeper green";
  EXPECT_TRUE(is_grey(box_colour(img, 2, 4)));   // room 11: never entered
  EXPECT_TRUE(is_white(box_colour(img, 0, 0)));  // no room left of room 0
  EXPECT_TRUE(is_white(box_colour(img, 2, 0)));
}

TEST(VisitMap, RoomsWithoutALayoutAreDrawnInRowsOfEight) {
  const cv::Mat img = draw_visit_map({{0, 1}, {3, 2}, {4, 2}, {5, 2}, {6, 1}, {7, 1}, {8, 1}, {9, 1}, {12, 2}}, 2, {});
  EXPECT_EQ(img.cols, 8 * kCell);
  EXPECT_EQ(img.rows, kVisitMapTitlePixels + 2 * kCell);
  for (int col = 0; col < 8; ++col) EXPECT_TRUE(is_green(box_colour(img, 0, col))) << col;
  EXPECT_TRUE(is_green(box_colour(img, 1, 0)));  // the ninth room
  EXPECT_TRUE(is_white(box_colour(img, 1, 1)));
}

}  // namespace
}  // namespace xacktr::runtime
