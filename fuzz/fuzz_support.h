// Shared by the libFuzzer harnesses of fuzz/ (one per parser or restore path, docs/fuzzing.md) and
// by fuzz_seeds, which writes their seed corpora: the objects each harness feeds its input to,
// the checksum repair that lets mutations reach the parsers behind a checksum, and the check that
// turns a broken property into a crash libFuzzer keeps.
//
// Every harness checks a property, not only "no crash": a rejected input throws Error(kBadInput)
// and leaves the object as it was; an accepted one round-trips (serialize -> parse -> equal).
// Any other exception escapes the harness and ends the run as a finding.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "xacktr/core/error.h"
#include "xacktr/emu/env.h"
#include "xacktr/kfac/config.h"
#include "xacktr/kfac/kfac_optimizer.h"
#include "xacktr/nn/architecture.h"

namespace xacktr::fuzz {

// A copy of `data` in which every common header (core/format_header.h) whose payload fits carries
// the right checksum: for each "XAKT" magic, from the last to the first (so nested blobs, as a
// wrapper's snapshot, are repaired before the blob around them), the checksum field is rewritten
// over the payload its size field names. Sizes, kinds, versions and hashes stay as mutated.
[[nodiscard]] std::vector<std::uint8_t> repair_checksums(std::span<const std::uint8_t> data);

// The input as text (the text parsers' harnesses).
[[nodiscard]] std::string_view as_text(std::span<const std::uint8_t> data) noexcept;

// Prints "<harness>: property violated: <what>" to stderr and aborts (libFuzzer saves the input).
[[noreturn]] void property_failed(std::string_view harness, std::string_view what);
inline void check(bool holds, std::string_view harness, std::string_view what) {
  if (!holds) property_failed(harness, what);
}

// The same with the first differing byte offset and both sizes in the message.
void check_same_bytes(std::span<const std::uint8_t> got, std::span<const std::uint8_t> want, std::string_view harness,
                      std::string_view what);

// Whether a message is printable ASCII (tabs and newlines allowed): no raw input bytes in it.
[[nodiscard]] bool is_printable_message(std::string_view message) noexcept;

// Runs `parse`; true when it accepted the input, false when it threw Error(kBadInput). Every other
// outcome (another Error kind, std::bad_alloc, any other exception) is a finding.
template <typename Parse>
bool accepted(std::string_view harness, Parse&& parse) {
  try {
    std::forward<Parse>(parse)();
    return true;
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kBadInput) property_failed(harness, std::string("not a bad-input error: ") + e.what());
    check(*e.what() != '\0', harness, "a rejection without a message");
    check(is_printable_message(e.what()), harness, std::string("a rejection message with raw bytes: ") + e.what());
    return false;
  }
}

// The fixtures, built once per harness process. Env fixtures are in a state reached by playing
// (reset and a fixed action sequence), so their snapshots are not only reset states.
[[nodiscard]] std::unique_ptr<emu::Env> console_env();  // cart:montezuma-like
[[nodiscard]] std::unique_ptr<emu::Env> maze_env();     // maze:my-way-home
// Every preprocessing wrapper (sticky actions, no-op reset, action repeat with max-pool, episodic
// life, time limit, grayscale, HUD mask, resize, frame stack) over the console core.
[[nodiscard]] std::unique_ptr<emu::Env> wrapped_env();
// Plays `steps` steps of a fixed action pattern (resetting on terminals).
void play(emu::Env& env, int steps, std::uint64_t seed);

// The restore property on `env` (the env is left as it was, whatever the input): a rejected blob
// leaves the env's snapshot unchanged; an accepted one round-trips (its snapshot, restored again,
// gives the same bytes) and replays: the same actions from it give the same frames and rewards.
void check_env_restore(std::string_view harness, emu::Env& env, std::span<const std::uint8_t> data);

// A small network (fast to build and check), for the nn checkpoint harness.
[[nodiscard]] nn::Architecture small_architecture();
// Small K-FAC layers that take every inverse path (eigen, Cholesky, low-rank A), and their config.
[[nodiscard]] std::vector<kfac::LayerShape> kfac_layers();
[[nodiscard]] kfac::KfacConfig kfac_config();
// An optimizer over kfac_layers() after `updates` updates on a fixed stream of statistics and
// gradients (from 3 on it holds a preconditioner, from 5 a scheduled one too).
[[nodiscard]] std::unique_ptr<kfac::KfacOptimizer> trained_kfac(int updates);
// Its save_state blob.
[[nodiscard]] std::vector<std::uint8_t> kfac_state(const kfac::KfacOptimizer& opt);

}  // namespace xacktr::fuzz
