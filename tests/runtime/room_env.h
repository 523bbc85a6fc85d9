// A scripted Env with rooms for the visit-count tests: info("room") after raw step s is
// rooms[s % rooms.size()] (rooms[0] right after reset); the episode ends after `episode_length`
// steps. Frames are a pure function of (seed, step) so that observations differ between steps.
// info("rooms_seen") has bit r set once room r (0..62) was entered this episode; the milestones
// "room_6" and "room_7" are its bits 6 and 7.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "xacktr/core/error.h"
#include "xacktr/emu/env.h"
#include "xacktr/emu/snapshot.h"

namespace xacktr::testing {

class RoomEnv final : public emu::Env {
 public:
  RoomEnv(std::vector<int> rooms, int episode_length, int width = 16, int height = 12)
      : rooms_(std::move(rooms)), episode_length_(episode_length) {
    spec_.name = "test:rooms";
    spec_.frame = {width, height, 3, emu::PixelLayout::kInterleaved};
    spec_.action_names = {"A0", "A1", "A2", "A3"};
    spec_.info_names = {"step", "room", "rooms_seen"};
    spec_.milestones = {{"room_6", 2, std::int64_t{1} << 6}, {"room_7", 2, std::int64_t{1} << 7}};
    frame_.resize(spec_.frame.bytes());
    refresh();
  }
  // rooms[s] = (s / period) % count for s in 0..length: every room in turn, `period` steps each.
  static std::vector<int> cycle(int period, int count, int length) {
    std::vector<int> rooms;
    for (int s = 0; s <= length; ++s) rooms.push_back((s / period) % count);
    return rooms;
  }
  const emu::EnvSpec& spec() const noexcept override { return spec_; }
  void reset(std::uint64_t seed) override {
    seed_ = seed;
    step_ = 0;
    refresh();
  }
  emu::StepResult step(int action) override {
    emu::check_action(spec_, action);
    ++step_;
    refresh();
    emu::StepResult r;
    r.reward = action == 1 ? 1.0F : 0.0F;
    r.terminal = step_ >= episode_length_;
    return r;
  }
  emu::FrameView frame() const noexcept override { return {frame_.data(), spec_.frame}; }
  std::span<const std::int64_t> info() const noexcept override { return info_; }
  std::uint64_t content_hash() const noexcept override { return 0x2003ULL; }
  void snapshot_into(std::vector<std::uint8_t>& out) const override {
    emu::SnapshotWriter snap(out, spec_.name, 1, content_hash());
    snap.writer().put(seed_);
    snap.writer().put(step_);
    snap.finish();
  }
  void restore(std::span<const std::uint8_t> blob) override {
    ByteReader r = emu::open_snapshot(blob, spec_.name, 1, content_hash());
    const auto seed = r.get<std::uint64_t>();
    const auto step = r.get<int>();
    r.expect_end();
    seed_ = seed;
    step_ = step;
    refresh();
  }

 private:
  void refresh() {
    std::int64_t seen = 0;
    for (int s = 0; s <= step_; ++s) {
      const int room = rooms_[static_cast<std::size_t>(s) % rooms_.size()];
      if (room >= 0 && room < 63) seen |= std::int64_t{1} << room;
    }
    info_ = {step_, rooms_[static_cast<std::size_t>(step_) % rooms_.size()], seen};
    for (std::size_t i = 0; i < frame_.size(); ++i) {
      frame_[i] = static_cast<std::uint8_t>((seed_ + 13U * static_cast<unsigned>(step_) + 7U * i) & 0xFFU);
    }
  }
  std::vector<int> rooms_;
  int episode_length_;
  emu::EnvSpec spec_;
  std::uint64_t seed_ = 0;
  int step_ = 0;
  std::array<std::int64_t, 3> info_{};
  std::vector<std::uint8_t> frame_;
};

}  // namespace xacktr::testing
