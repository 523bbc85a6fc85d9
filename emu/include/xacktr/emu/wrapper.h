// Base for Env decorators (preprocessing and friends). A wrapper owns its inner env, forwards
// what it does not change, and nests the inner snapshot inside its own:
//   SNAP blob { name "<core name>|<tag>", wrapper state..., u32 n, inner SNAP blob (n bytes) }
// Threading: like Env, one thread at a time.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "xacktr/core/binary_io.h"
#include "xacktr/emu/env.h"

namespace xacktr::emu {

class EnvWrapper : public Env {
 public:
  explicit EnvWrapper(std::unique_ptr<Env> inner, const std::string& tag);

  [[nodiscard]] const EnvSpec& spec() const noexcept override { return spec_; }
  void reset(std::uint64_t seed) override { inner_->reset(seed); }
  StepResult step(int action) override { return inner_->step(action); }
  [[nodiscard]] FrameView frame() const noexcept override { return inner_->frame(); }
  [[nodiscard]] std::span<const std::int64_t> info() const noexcept override { return inner_->info(); }
  [[nodiscard]] std::uint64_t content_hash() const noexcept override { return inner_->content_hash(); }
  void snapshot_into(std::vector<std::uint8_t>& out) const final;
  void restore(std::span<const std::uint8_t> snapshot) final;

  [[nodiscard]] Env& inner() noexcept { return *inner_; }
  [[nodiscard]] const Env& inner() const noexcept { return *inner_; }

 protected:
  // Version of this wrapper's own state layout (bump on change).
  [[nodiscard]] virtual std::uint32_t state_version() const noexcept { return 1; }
  // Appends this wrapper's own state (not the inner env's).
  virtual void save_state(ByteWriter& /*writer*/) const {}
  // Parses this wrapper's state into a pending form and returns a function that commits it.
  // Must not modify *this: the inner restore may still fail. Throws Error(kBadInput) on damage.
  virtual std::function<void()> load_state(ByteReader& /*reader*/) {
    return [] {};
  }

  EnvSpec spec_;  // starts as the inner spec; constructors of subclasses adjust it

 private:
  std::unique_ptr<Env> inner_;
  std::string snapshot_name_;
};

// The core under a chain of wrappers (`env` itself when it is not a wrapper): the env whose
// snapshots expert trajectories store and whose frames a person wants to see.
[[nodiscard]] Env& innermost(Env& env) noexcept;
[[nodiscard]] const Env& innermost(const Env& env) noexcept;

}  // namespace xacktr::emu
