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

}  // namespace

void save_run_state(const std::filesystem::path& path, const nn::Architecture& arch, const Learner& learner,
                    const ExperienceSource& source, const RunBook& book) {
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
  source.save_state(w);
  finish_format(out, at);
  std::filesystem::create_directories(path.parent_path());
  write_file_atomic(path, out);
}

void check_run_state(const std::filesystem::path& path, const nn::Architecture& arch) {
  check_resumable(path, open_run(path, &arch).version);
}

void load_run_state(const std::filesystem::path& path, const nn::Architecture& arch, Learner& learner,
                    ExperienceSource& source, RunBook& book) {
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
  for (std::uint32_t i = 0; i < window; ++i) loaded.recent_returns.push_back(r.get_finite<double>("recent return"));
  loaded.action_rng = get_rng(r);
  loaded.expert_rng = get_rng(r);
  source.load_state(r);
  r.expect_end();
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
