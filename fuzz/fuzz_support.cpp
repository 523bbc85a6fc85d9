#include "fuzz_support.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "kfac_test_util.h"
#include "xacktr/core/binary_io.h"
#include "xacktr/core/format_header.h"
#include "xacktr/core/hash.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"

namespace xacktr::fuzz {
namespace {

constexpr std::size_t kSizeField = 24;
constexpr std::size_t kChecksumField = 32;

std::uint64_t load_u64(const std::uint8_t* at) {
  std::uint64_t v = 0;
  std::memcpy(&v, at, sizeof v);
  return v;
}

}  // namespace

std::vector<std::uint8_t> repair_checksums(std::span<const std::uint8_t> data) {
  std::vector<std::uint8_t> bytes(data.begin(), data.end());
  if (bytes.size() < kFormatHeaderSize) return bytes;
  // Every header's start, found with memmem (one call per header: a memcmp at every byte, traced
  // by libFuzzer, cost more than the load itself on megabyte inputs), repaired from the last one
  // back so that nested payloads are fixed before the checksums that cover them.
  std::vector<std::size_t> headers;
  const std::size_t last_start = bytes.size() - kFormatHeaderSize;
  for (std::size_t from = 0; from <= last_start;) {
    const void* hit = ::memmem(bytes.data() + from, last_start + 4 - from, "XAKT", 4);
    if (hit == nullptr) break;
    headers.push_back(static_cast<std::size_t>(static_cast<const std::uint8_t*>(hit) - bytes.data()));
    from = headers.back() + 1;
  }
  for (auto it = headers.rbegin(); it != headers.rend(); ++it) {
    const std::size_t at = *it;
    const std::uint64_t size = load_u64(bytes.data() + at + kSizeField);
    const std::size_t payload_at = at + kFormatHeaderSize;
    if (size > bytes.size() - payload_at) continue;
    const std::uint64_t sum = hash64(std::span(bytes).subspan(payload_at, static_cast<std::size_t>(size)));
    std::memcpy(bytes.data() + at + kChecksumField, &sum, sizeof sum);
  }
  return bytes;
}

std::string_view as_text(std::span<const std::uint8_t> data) noexcept {
  return {reinterpret_cast<const char*>(data.data()), data.size()};
}

void property_failed(std::string_view harness, std::string_view what) {
  std::fprintf(stderr, "%.*s: property violated: %.*s\n", static_cast<int>(harness.size()), harness.data(),
               static_cast<int>(what.size()), what.data());
  std::abort();
}

bool is_printable_message(std::string_view message) noexcept {
  return std::all_of(message.begin(), message.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return (u >= 0x20 && u <= 0x7e) || c == '\n' || c == '\t';
  });
}

void check_same_bytes(std::span<const std::uint8_t> got, std::span<const std::uint8_t> want, std::string_view harness,
                      std::string_view what) {
  // Equal sizes and 64-bit hashes count as equal: libFuzzer traces every memcmp byte by byte,
  // which made this comparison of megabyte checkpoints the harnesses' main cost.
  if (got.size() == want.size() && hash64(got) == hash64(want)) return;
  const auto first_difference = [&](std::size_t at) {
    while (at < got.size() && at < want.size() && got[at] == want[at]) ++at;
    return at;
  };
  const std::size_t at = first_difference(0);
  // A header's checksum differs whenever its payload does: name the payload's first difference too.
  const std::size_t in_payload = first_difference(std::max(at + 1, kFormatHeaderSize));
  property_failed(harness, std::string(what) + " (first difference at byte " + std::to_string(at) +
                               ", after the header at byte " + std::to_string(in_payload) + "; sizes " +
                               std::to_string(got.size()) + " and " + std::to_string(want.size()) + ")");
}

void play(emu::Env& env, int steps, std::uint64_t seed) {
  const int actions = static_cast<int>(env.spec().action_names.size());
  for (int s = 0; s < steps; ++s) {
    if (env.step(static_cast<int>((seed * 7 + static_cast<std::uint64_t>(s) * 5 + s / 9) % actions)).terminal) {
      env.reset(++seed);
    }
  }
}

namespace {

// Frames and rewards of a few steps from the env's current state (fewer if the episode ends; an
// env whose restored state is already terminal may refuse to step, which counts as no steps).
std::vector<std::uint8_t> replay(emu::Env& env) {
  std::vector<std::uint8_t> out;
  try {
    for (int s = 0; s < 3; ++s) {
      const emu::StepResult r = env.step(s % static_cast<int>(env.spec().action_names.size()));
      const auto frame = env.frame().bytes();
      out.insert(out.end(), frame.begin(), frame.end());
      out.push_back(static_cast<std::uint8_t>(r.terminal));
      const auto* reward = reinterpret_cast<const std::uint8_t*>(&r.reward);
      out.insert(out.end(), reward, reward + sizeof r.reward);
      if (r.terminal) break;
    }
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kInvalidArgument) throw;
  }
  return out;
}

}  // namespace

void check_env_restore(std::string_view harness, emu::Env& env, std::span<const std::uint8_t> data) {
  const std::vector<std::uint8_t> blob = repair_checksums(data);
  const std::vector<std::uint8_t> before = env.snapshot();
  if (!accepted(harness, [&] { env.restore(blob); })) {
    check(env.snapshot() == before, harness, "a rejected snapshot changed the env");
    return;
  }
  const std::vector<std::uint8_t> after = env.snapshot();
  env.restore(after);
  check_same_bytes(env.snapshot(), after, harness, "an accepted snapshot does not round-trip");
  const std::vector<std::uint8_t> first = replay(env);
  env.restore(after);
  check(replay(env) == first, harness, "two replays from one accepted snapshot differ");
  env.restore(before);
}

std::unique_ptr<emu::Env> console_env() {
  auto env = emu::make_env("cart:montezuma-like");
  env->reset(7);
  play(*env, 90, 7);
  return env;
}

std::unique_ptr<emu::Env> maze_env() {
  auto env = emu::make_env("maze:my-way-home");
  env->reset(3);
  play(*env, 40, 3);
  return env;
}

std::unique_ptr<emu::Env> wrapped_env() {
  emu::PreprocessConfig c;
  c.frame_skip = 2;
  c.sticky_action_prob = 0.25;
  c.noop_max = 5;
  c.episodic_life = true;
  c.max_episode_steps = 400;
  c.width = 24;
  c.height = 20;
  c.frame_stack = 3;
  auto env = emu::make_preprocessed(emu::make_env("cart:montezuma-like"), c);
  env->reset(5);
  play(*env, 30, 5);
  return env;
}

nn::Architecture small_architecture() {
  nn::Architecture a;
  a.in_channels = 2;
  a.in_height = 12;
  a.in_width = 10;
  a.convs = {{4, 3, 2}, {3, 2, 1}};
  a.fc_units = 6;
  a.num_actions = 3;
  return a;
}

std::vector<kfac::LayerShape> kfac_layers() {
  return {
      {kfac::LayerKind::kConv, 10, 4, 9, "conv"},
      {kfac::LayerKind::kFullyConnected, 13, 6, 1, "fc"},
      {kfac::LayerKind::kFullyConnected, 7, 3, 1, "head"},
      {kfac::LayerKind::kFullyConnected, 41, 5, 1, "wide"},
  };
}

kfac::KfacConfig kfac_config() {
  kfac::KfacConfig c;
  c.background_refresh = false;
  c.cold_iterations = 2;
  c.refresh_interval_updates = 3;
  c.refresh_lag_updates = 2;
  c.eigen_max_dim = 12;
  c.low_rank_a_rank = 10;
  c.low_rank_oversampling = 4;
  c.lr_decay_updates = 1000;
  return c;
}

std::unique_ptr<kfac::KfacOptimizer> trained_kfac(int updates) {
  using kfac::testing::random_inputs;
  using kfac::testing::random_rows;
  const std::vector<kfac::LayerShape> layers = kfac_layers();
  auto opt = std::make_unique<kfac::KfacOptimizer>(layers, kfac_config());
  Rng rng(41);
  std::vector<kfac::RowMatrixXf> weights;
  weights.reserve(layers.size());
  for (const auto& l : layers) weights.push_back(random_rows(rng, l.out, l.in_with_bias, 0.1F));
  const int batch = 5;
  for (int u = 0; u < updates; ++u) {
    for (std::size_t i = 0; i < layers.size(); ++i) {
      const Eigen::Index rows = static_cast<Eigen::Index>(batch) * layers[i].spatial_locations;
      (void)opt->accumulate_statistics(static_cast<int>(i), random_inputs(rng, rows, layers[i].in_with_bias),
                                       random_rows(rng, rows, layers[i].out, 0.3F), batch);
    }
    std::vector<kfac::RowMatrixXf> grads;
    std::vector<kfac::ConstMatrixView> g;
    std::vector<kfac::MatrixView> w;
    grads.reserve(layers.size());
    g.reserve(layers.size());
    w.reserve(layers.size());
    for (const auto& l : layers) grads.push_back(random_rows(rng, l.out, l.in_with_bias));
    for (std::size_t i = 0; i < layers.size(); ++i) {
      g.emplace_back(grads[i].data(), grads[i].rows(), grads[i].cols());
      w.emplace_back(weights[i].data(), weights[i].rows(), weights[i].cols());
    }
    (void)opt->step(g, w);
  }
  return opt;
}

std::vector<std::uint8_t> kfac_state(const kfac::KfacOptimizer& opt) {
  std::vector<std::uint8_t> bytes;
  ByteWriter out(bytes);
  opt.save_state(out);
  return bytes;
}

}  // namespace xacktr::fuzz
