#include "train_checkpoint.h"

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
  std::uint32_t version = 0;
  std::uint64_t content_hash = 0;
  std::span<const std::uint8_t> payload;
};

OpenedRun open_run(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                   const nn::Architecture* arch) {
  FormatExpectation expect{.kind = "TRUN", .version = kRunStateVersion, .min_version = kOldestModelVersion};
  if (arch != nullptr) expect.content_hash = arch->hash();
  const auto opened = open_format(bytes, path.string(), expect);
  return {.version = opened.header.version, .content_hash = opened.header.content_hash, .payload = opened.payload};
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

}  // namespace

std::vector<std::uint8_t> read_run_state_file(const std::filesystem::path& path) {
  return read_format_file(path, {.kind = "TRUN", .version = kRunStateVersion, .min_version = kOldestModelVersion});
}

std::vector<std::uint8_t> run_state_bytes(const nn::Architecture& arch, const Learner& learner,
                                          const ExperienceSource& source, const RunBook& book, int ranks) {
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
  w.put(static_cast<std::uint32_t>(ranks));
  source.save_state(w);
  finish_format(out, at);
  return out;
}

void check_run_state(const std::filesystem::path& path, std::span<const std::uint8_t> bytes,
                     const nn::Architecture& arch) {
  check_resumable(path, open_run(bytes, path, &arch).version);
}

void load_run_state(const std::filesystem::path& path, std::span<const std::uint8_t> bytes,
                    const nn::Architecture& arch, Learner& learner, ExperienceSource& source, RunBook& book,
                    int ranks) {
  const OpenedRun run = open_run(bytes, path, &arch);
  check_resumable(path, run.version);
  ByteReader r(run.payload, path.string());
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
  for (std::uint32_t i = 0; i < window; ++i) loaded.recent_returns.push_back(r.get_finite<double>("recent return"));
  loaded.action_rng = get_rng(r);
  loaded.expert_rng = get_rng(r);
  const std::uint32_t written_ranks = run.version >= 4 ? r.get_in_range<std::uint32_t>(1, 1U << 20U, "rank count") : 1;
  if (written_ranks != static_cast<std::uint32_t>(ranks)) {
    r.fail("written by a run of " + std::to_string(written_ranks) + " rank(s), and this run has " +
           std::to_string(ranks) +
           (written_ranks > 1 ? ": resume it with mpirun -np " + std::to_string(written_ranks)
                              : ": resume it without mpirun"));
  }
  source.load_state(r);
  r.expect_end();
  book = std::move(loaded);
}

std::vector<float> load_run_params(const std::filesystem::path& path, const nn::Architecture& arch,
                                   std::size_t param_count) {
  const std::vector<std::uint8_t> bytes = read_run_state_file(path);
  const OpenedRun run = open_run(bytes, path, nullptr);
  ByteReader r(run.payload, path.string());
  const std::string described = r.get_string();
  if (described != arch.describe() || run.content_hash != arch.hash()) {
    throw_bad_input(path.string(), "its network (" + described + ") does not match config.json's env and settings");
  }
  std::vector<float> params(param_count);
  r.get_array(std::span(params), "parameters");
  return params;
}

}  // namespace xacktr::runtime::detail
