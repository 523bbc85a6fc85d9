#include "xacktr/expert/solver.h"

#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/expert/recorder.h"

namespace xacktr::expert {

ExpertDataset solve_dataset(const DatasetMeta& meta, Solver& solver, const SolveOptions& options, SolveReport* report,
                            const EnvMaker& maker, const std::function<void(const SolveReport&)>& progress) {
  if (options.episodes < 1) throw_invalid_argument("solve: episodes must be at least 1");
  Recorder recorder(meta, maker);
  const std::unique_ptr<emu::Env> scratch = make_dataset_env(meta, "solver (" + meta.env_name + ")", maker);
  SolveReport r;
  for (std::uint64_t seed = options.first_seed; r.episodes < options.episodes; ++seed) {
    if (r.failures > options.max_failures) {
      throw Error(ErrorKind::kInternal, "solver '" + solver.name() + "' failed on " + std::to_string(r.failures) +
                                            " seeds of " + meta.env_name + " (last seed " + std::to_string(seed - 1) +
                                            ")");
    }
    scratch->reset(seed);
    Rng rng(hash64(solver.name(), seed));
    const std::optional<std::vector<int>> plan = solver.plan(*scratch, seed, rng);
    bool ok = false;
    if (plan && !plan->empty()) {
      recorder.begin_episode(seed, "solver:" + solver.name());
      bool life_lost = false;
      for (const int action : *plan) {
        if (recorder.episode_over()) break;
        life_lost = recorder.step(action).life_lost || life_lost;
      }
      ok = (recorder.episode_over() || !options.require_terminal) && (options.allow_life_loss || !life_lost) &&
           !recorder.episode_truncated() && recorder.episode_steps() == plan->size() &&
           recorder.episode_return() >= options.min_return;
    }
    if (ok) {
      recorder.keep();
      ++r.episodes;
      r.steps += recorder.dataset().trajectories.back().steps();
    } else {
      recorder.discard();
      ++r.failures;
    }
    if (progress) progress(r);
  }
  if (report) *report = r;
  return recorder.dataset();
}

}  // namespace xacktr::expert
