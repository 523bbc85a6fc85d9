#include "train_checkpoint.h"

#include <cmath>
#include <limits>
#include <string>

#include "xacktr/core/binary_io.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/format_header.h"

namespace xacktr::runtime::detail {
namespace {

// A TRUN file of any readable version; with `arch`, it must belong to that network (content hash).
struct OpenedRun {
  std::vector<std::uint8_t> bytes;
  std::uint32_t version = 0;
  std::uint64_t content_hash = 0;
  std::size_t payload_offset = 0;
  std::size_t payload_size = 0;
};

OpenedRun open_run(const std::filesystem::path& path, const nn::Architecture* arch) {
  OpenedRun run;
  run.bytes = read_file(path);
  FormatExpectation expect{.kind = "TRUN", .version = kRunStateVersion, .min_version = kOldestModelVersion};
  if (arch != nullptr) expect.content_hash = arch->hash();
  const auto opened = open_format(run.bytes, path.string(), expect);
  run.version = opened.header.version;
  run.content_hash = opened.header.content_hash;
  run.payload_offset = static_cast<std::size_t>(opened.payload.data() - run.bytes.data());
  run.payload_size = opened.payload.size();
  return run;
}

void check_resumable(const std::filesystem::path& path, std::uint32_t version) {
  if (version < kOldestResumableVersion) {
    throw_bad_input(path.string(), "TRUN version " + std::to_string(version) +
                                       " (written before per-episode visit counts) cannot be resumed by this build, "
                                       "which resumes versions " +
                                       std::to_string(kOldestResumableVersion) + ".." +
                                       std::to_string(kRunStateVersion) +
                                       "; start a new run (xacktr eval still reads its parameters)");
  }
}

double finite(ByteReader& r, const char* what) {
  const auto v = r.get<double>();
  if (!std::isfinite(v)) r.fail(std::string(what) + " is not finite");
  return v;
}

}  // namespace

void save_run_state(const std::filesystem::path& path, const nn::Architecture& arch, const Learner& learner,
                    const ActorPool& pool, const RunBook& book) {
  std::vector<std::uint8_t> out;
  const auto at = begin_format(out, "TRUN", kRunStateVersion, arch.hash());
  ByteWriter w(out);
  w.put_string(arch.describe());
  w.put_array(learner.params());
  w.put_string(to_string(learner.optimizer().kind()));
  learner.save_state(w);
  w.put(book.update);
  w.put(book.frames);
  w.put(book.episodes);
  w.put(static_cast<std::uint32_t>(book.recent_returns.size()));
  for (double v : book.recent_returns) w.put(v);
  put_rng(w, book.action_rng);
  put_rng(w, book.expert_rng);
  w.put(static_cast<std::uint32_t>(pool.size()));
  const std::vector<ActorPool::EnvCounters> counters = pool.counters();
  std::vector<std::uint8_t> snap;
  for (int i = 0; i < pool.size(); ++i) {
    const auto& c = counters[static_cast<std::size_t>(i)];
    w.put(c.episodes);
    w.put(c.episode_return);
    w.put(static_cast<std::int32_t>(c.episode_length));
    w.put(static_cast<std::uint32_t>(c.visited.size()));
    for (const std::uint32_t key : c.visited) w.put(key);
    snap.clear();
    pool.env(i).snapshot_into(snap);
    w.put(static_cast<std::uint32_t>(snap.size()));
    w.put_bytes(snap);
  }
  for (const auto& rng : book.reset_rngs) put_rng(w, rng);
  finish_format(out, at);
  std::filesystem::create_directories(path.parent_path());
  write_file_atomic(path, out);
}

void check_run_state(const std::filesystem::path& path, const nn::Architecture& arch) {
  check_resumable(path, open_run(path, &arch).version);
}

void load_run_state(const std::filesystem::path& path, const nn::Architecture& arch, Learner& learner, ActorPool& pool,
                    RunBook& book) {
  const OpenedRun run = open_run(path, &arch);
  check_resumable(path, run.version);
  ByteReader r(std::span(run.bytes).subspan(run.payload_offset, run.payload_size), path.string());
  if (r.get_string() != arch.describe()) r.fail("architecture differs from this run's");
  std::vector<float> params(learner.params().size());
  r.get_array(std::span(params), "parameters");
  const std::string optimizer = run.version >= 3 ? r.get_string(64) : "kfac";
  const std::string expected = to_string(learner.optimizer().kind());
  if (optimizer != expected) {
    r.fail("written by a run with optimizer '" + optimizer + "', and this run's config says '" + expected +
           "' (resume with --optimizer " + optimizer + ")");
  }
  learner.set_params(params);
  learner.load_state(r);
  RunBook loaded;
  // A valid checksum proves the bytes, not the values: every counter is range-checked too.
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  loaded.update = r.get_in_range<std::int64_t>(0, kMax, "update count");
  loaded.frames = r.get_in_range<std::int64_t>(0, kMax, "frame count");
  loaded.episodes = r.get_in_range<std::int64_t>(0, kMax, "episode count");
  const auto window = r.get_in_range<std::uint32_t>(0, kReturnWindow, "return window");
  for (std::uint32_t i = 0; i < window; ++i) loaded.recent_returns.push_back(finite(r, "recent return"));
  loaded.action_rng = get_rng(r);
  loaded.expert_rng = get_rng(r);
  const auto envs = static_cast<std::uint32_t>(pool.size());
  const auto n = r.get_in_range<std::uint32_t>(envs, envs, "env count");
  std::vector<ActorPool::EnvCounters> counters(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    auto& c = counters[i];
    c.episodes = r.get_in_range<std::int64_t>(0, kMax, "env episode count");
    c.episode_return = finite(r, "env episode return");
    c.episode_length = r.get_in_range<std::int32_t>(0, std::numeric_limits<std::int32_t>::max(), "env episode length");
    const std::uint32_t space = pool.visits(static_cast<int>(i)).key_space();
    const auto visited = r.get_in_range<std::uint32_t>(0, space, "visited places");
    for (std::uint32_t k = 0; k < visited; ++k) {
      const auto key = r.get_in_range<std::uint32_t>(c.visited.empty() ? 0 : c.visited.back() + 1,
                                                     space == 0 ? 0 : space - 1, "visited place");
      c.visited.push_back(key);
    }
    const auto size = r.get<std::uint32_t>();
    pool.env(static_cast<int>(i)).restore(r.get_bytes(size, "env snapshot"));
  }
  loaded.reset_rngs.reserve(book.reset_rngs.size());
  for (std::size_t i = 0; i < book.reset_rngs.size(); ++i) loaded.reset_rngs.push_back(get_rng(r));
  r.expect_end();
  pool.set_counters(counters);
  book = std::move(loaded);
}

std::vector<float> load_run_params(const std::filesystem::path& path, const nn::Architecture& arch,
                                   std::size_t param_count) {
  const OpenedRun run = open_run(path, nullptr);
  ByteReader r(std::span(run.bytes).subspan(run.payload_offset, run.payload_size), path.string());
  const std::string described = r.get_string();
  if (described != arch.describe() || run.content_hash != arch.hash()) {
    throw_bad_input(path.string(), "its network (" + described + ") does not match config.json's env and settings");
  }
  std::vector<float> params(param_count);
  r.get_array(std::span(params), "parameters");
  return params;
}

}  // namespace xacktr::runtime::detail
