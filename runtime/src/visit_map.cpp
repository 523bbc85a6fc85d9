#include "xacktr/runtime/visit_map.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>

namespace xacktr::runtime {
namespace {

struct RoomPlace {
  int row = 0;
  int col = 0;
};

constexpr int kGridColumns = 8;  // rooms without a known place
constexpr int kMinColumns = 5;   // room for the title
const cv::Scalar kText(40, 40, 40);
const cv::Scalar kUnvisited(225, 225, 225);

}  // namespace

cv::Mat draw_visit_map(const std::map<std::int64_t, int>& entered, int episodes,
                       const std::vector<emu::MapPlace>& room_map) {
  std::map<std::int64_t, RoomPlace> places;
  for (const auto& p : room_map) places[p.room] = {p.row, p.col};
  int rows = 0;
  int cols = kMinColumns;
  for (const auto& [room, place] : places) {
    rows = std::max(rows, place.row + 1);
    cols = std::max(cols, place.col + 1);
  }
  const int first_extra_row = rows;
  int extra = 0;
  for (const auto& [room, n] : entered) {
    if (places.count(room) != 0) continue;
    places[room] = {first_extra_row + extra / kGridColumns, extra % kGridColumns};
    ++extra;
  }
  if (extra > 0) {
    rows = first_extra_row + (extra + kGridColumns - 1) / kGridColumns;
    cols = std::max(cols, std::min(extra, kGridColumns));
  }
  const int cell = kVisitMapCellPixels;
  cv::Mat img(kVisitMapTitlePixels + std::max(rows, 1) * cell, cols * cell, CV_8UC3, cv::Scalar(255, 255, 255));
  for (const auto& [room, place] : places) {
    const int x = place.col * cell;
    const int y = kVisitMapTitlePixels + place.row * cell;
    const auto it = entered.find(room);
    const int n = it == entered.end() ? 0 : it->second;
    // From pale to full green with the share of episodes that entered the room.
    const double f = n == 0 ? 0.0 : 0.25 + 0.75 * std::clamp(static_cast<double>(n) / std::max(1, episodes), 0.0, 1.0);
    const cv::Scalar colour = n == 0 ? kUnvisited : cv::Scalar(255 * (1 - f), 255 * (1 - 0.45 * f), 255 * (1 - f));
    const cv::Scalar text = f > 0.6 ? cv::Scalar(255, 255, 255) : kText;  // readable on deep green
    cv::rectangle(img, {x + 3, y + 3, cell - 6, cell - 6}, colour, cv::FILLED);
    cv::putText(img, std::to_string(room), {x + 10, y + 30}, cv::FONT_HERSHEY_SIMPLEX, 0.7, text, 2, cv::LINE_AA);
    if (n > 0) {
      cv::putText(img, std::to_string(n) + "/" + std::to_string(episodes), {x + 10, y + 70}, cv::FONT_HERSHEY_SIMPLEX,
                  0.55, text, 1, cv::LINE_AA);
    }
  }
  const std::string title = "rooms entered by " + std::to_string(episodes) + " evaluation episodes";
  cv::putText(img, title, {8, 26}, cv::FONT_HERSHEY_SIMPLEX, 0.55, kText, 1, cv::LINE_AA);
  return img;
}

}  // namespace xacktr::runtime
