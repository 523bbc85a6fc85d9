// The room-visit map of `xacktr eval --visits` (like the paper's Figure 5, "rooms explored during
// a sample evaluation"): one box per room, placed as on the game's map where the env has one
// (EnvSpec::room_map; cart:montezuma-like: its 3/5/4 pyramid, docs/montezuma-like.md), else in
// rows of 8 by room id;
// each box is shaded by the share of evaluation episodes that entered the room and labelled with
// the room id and "entered/episodes". Rooms of a known layout that no episode entered are grey.
#pragma once

#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "xacktr/emu/env.h"

namespace xacktr::runtime {

inline constexpr int kVisitMapCellPixels = 96;  // one room box, with a 3-pixel margin
inline constexpr int kVisitMapTitlePixels = 40;

// `entered`: room -> number of episodes (of `episodes`) that entered it; `room_map`: the env's
// (EnvSpec::room_map). Rooms outside the map (or all, without one) are placed in rows of 8 below it. BGR, white
// background; the image is (kVisitMapTitlePixels + rows * kVisitMapCellPixels) x max(cols, 5) * kVisitMapCellPixels.
[[nodiscard]] cv::Mat draw_visit_map(const std::map<std::int64_t, int>& entered, int episodes,
                                     const std::vector<emu::MapPlace>& room_map);

}  // namespace xacktr::runtime
