#include "xacktr/runtime/trainer.h"

#include <optional>
#include <string>

#include "trainer_parts.h"
#include "training_run.h"
#include "wall_clock.h"
#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/log.h"
#include "xacktr/emu/registry.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/state_reset.h"
#include "xacktr/nn/losses.h"
#include "xacktr/runtime/actor_pool_source.h"
#include "xacktr/runtime/rank_source.h"

namespace xacktr::runtime {
namespace detail {

InferencePolicy::InferencePolicy(const nn::Architecture& arch, int batch, int threads, Rng& action_rng,
                                 ActionDraws draws)
    : net_(arch), ws_(net_.layout(), batch, nn::WorkspaceMode::kInference), action_rng_(action_rng), draws_(draws) {
  net_.set_threads(threads);
}

void InferencePolicy::act(std::span<const std::uint8_t> obs, std::span<float> values, std::span<std::int32_t> actions) {
  const auto from = std::chrono::steady_clock::now();
  const int n = static_cast<int>(values.size());
  const bool record = record_ != nullptr && !actions.empty();
  nn::Workspace& ws = record ? *record_ : ws_;
  const int first = record ? recorded_ * n : 0;
  net_.forward(ws, obs, n, first);
  const int num_actions = net_.layout().num_actions();
  if (!actions.empty()) {
    for (int i = 0; i < draws_.skip_before; ++i) (void)action_rng_.next_u64();
    const nn::ConstMatrixMap<float> logits(ws.logits().data() + static_cast<std::ptrdiff_t>(first) * num_actions,
                                           num_actions, n);
    nn::sample_actions<float>(logits, action_rng_, actions);  // one draw per action
    for (int i = 0; i < draws_.skip_after; ++i) (void)action_rng_.next_u64();
  }
  const auto v = ws.values().subspan(static_cast<std::size_t>(first), static_cast<std::size_t>(n));
  std::copy(v.begin(), v.end(), values.begin());
  if (record) ++recorded_;
  seconds_ += seconds_since(from);
}

void InferencePolicy::fetch(ParameterChannel& channel, std::uint64_t at_least) {
  while (version_ < at_least) {
    if (!channel.wait_for_version(at_least)) return;  // closed
    if (channel.try_fetch(params_, version_)) net_.set_params(params_);
  }
}

void InferencePolicy::fetch_newest(ParameterChannel& channel) {
  if (channel.try_fetch(params_, version_)) net_.set_params(params_);
}

std::unique_ptr<emu::Env> TrainerParts::make_env(int i) const {
  auto core = hooks.make_core_env ? hooks.make_core_env(i) : emu::make_env(config.env);
  return emu::make_preprocessed(std::move(core), config.preprocess);
}

void TrainerParts::save_checkpoint() const {
  const std::vector<std::uint8_t> bytes = run_state_bytes(arch, *learner, *source, book, ranks->size());
  if (!writes_files()) return;
  std::filesystem::create_directories(config.out_dir);
  write_file_atomic(checkpoint_path(), bytes);
}

}  // namespace detail

namespace {

std::string rect_text(const std::optional<emu::Rect>& r) {
  if (!r) return "none";
  return "[" + std::to_string(r->x) + ", " + std::to_string(r->y) + ", " + std::to_string(r->width) + ", " +
         std::to_string(r->height) + "]";
}

// What makes the dataset's observations differ from the ones this run's agent sees ("" when
// nothing does): the expert batches hold the stacks the expert saw under the dataset's own
// preprocessing. `hud` is the core env's HUD (what mask_hud masks without an explicit mask).
// Sticky actions, no-op starts and episode limits change the dynamics, not what an observation
// means, so they may differ.
std::string observation_mismatch(const emu::PreprocessConfig& dataset, const emu::PreprocessConfig& run,
                                 const std::optional<emu::Rect>& hud) {
  auto differs = [](const std::string& what, const std::string& a, const std::string& b) {
    return what + " " + a + " (this run: " + b + ")";
  };
  auto number = [](int v) { return std::to_string(v); };
  auto flag = [](bool v) { return std::string(v ? "true" : "false"); };
  auto masked = [&hud](const emu::PreprocessConfig& p) { return p.mask_hud ? (p.mask ? p.mask : hud) : std::nullopt; };
  if (dataset.frame_skip != run.frame_skip)
    return differs("frame_skip", number(dataset.frame_skip), number(run.frame_skip));
  if (dataset.max_pool != run.max_pool) return differs("max_pool", flag(dataset.max_pool), flag(run.max_pool));
  if (dataset.grayscale != run.grayscale) return differs("grayscale", flag(dataset.grayscale), flag(run.grayscale));
  if (masked(dataset) != masked(run)) {
    return differs("the masked region", rect_text(masked(dataset)), rect_text(masked(run)));
  }
  if (dataset.width != run.width || dataset.height != run.height) {
    return differs("the size", number(dataset.width) + "x" + number(dataset.height),
                   number(run.width) + "x" + number(run.height));
  }
  if (dataset.frame_stack != run.frame_stack) {
    return differs("frame_stack", number(dataset.frame_stack), number(run.frame_stack));
  }
  return {};
}

// The default experience source: this rank's envs (all config.num_envs for one process) in this
// process, rank r holding the run's envs [r n, (r + 1) n).
std::unique_ptr<ExperienceSource> actor_pool_source(const detail::TrainerParts& m,
                                                    std::shared_ptr<const expert::ExpertStateResetter> resetter) {
  const int first = m.ranks->rank() * m.local_envs;
  std::vector<std::unique_ptr<emu::Env>> envs;
  envs.reserve(static_cast<std::size_t>(m.local_envs));
  for (int i = 0; i < m.local_envs; ++i) envs.push_back(m.make_env(first + i));
  return std::make_unique<ActorPoolSource>(
      std::move(envs), ActorPoolSourceOptions{.actor_threads = m.config.actor_threads,
                                              .caller_steps = m.config.mode == TrainMode::kSynchronous,
                                              .seed = m.config.seed,
                                              .frame_skip = m.config.preprocess.frame_skip,
                                              .first_env_index = first,
                                              .run_envs = m.config.num_envs,
                                              .clip_rewards = m.config.clip_rewards,
                                              .resetter = std::move(resetter),
                                              .reset_probability = m.config.expert_reset_probability});
}

// The checkpoint's bytes on every rank: rank 0 reads the file (the run folder is its alone) and
// broadcasts them. A rank that cannot read it throws; in an MPI job the tool then aborts the job.
std::vector<std::uint8_t> read_checkpoint(const detail::TrainerParts& m) {
  std::vector<std::uint8_t> bytes;
  if (m.writes_files()) bytes = detail::read_run_state_file(m.checkpoint_path());
  if (m.ranks->size() > 1) m.ranks->broadcast(bytes, 0);
  return bytes;
}

// Data-parallel runs: this rank's share of the envs. Both shares the Learner takes (rank_share of
// num_envs and expert_batch) are checked here, so that an uneven split is refused before anything
// is built, with one message for both.
int local_env_count(const TrainConfig& c, const Communicator& ranks) {
  const int n = ranks.size();
  if (c.num_envs % n != 0 || c.expert_batch % n != 0) {
    throw_invalid_argument("num_envs (" + std::to_string(c.num_envs) + ") and expert_batch (" +
                           std::to_string(c.expert_batch) + ") must be multiples of the rank count (" +
                           std::to_string(n) + ")");
  }
  return c.num_envs / n;
}

}  // namespace

Trainer::Trainer(TrainConfig config, TrainerHooks hooks, bool resume) : config_(std::move(config)), resuming_(resume) {
  config_.validate();
  impl_ = std::make_unique<detail::TrainerParts>();
  detail::TrainerParts& m = *impl_;
  m.config = resolve_threads(config_);  // config_ keeps "auto" for config.json
  m.hooks = std::move(hooks);
  m.ranks = m.hooks.ranks ? std::move(m.hooks.ranks) : make_single_process_communicator();
  m.learner_ranks = m.ranks->split();
  m.local_envs = local_env_count(config_, *m.ranks);
  const int rank = m.ranks->rank();
  const int ranks = m.ranks->size();
  const auto probe = m.make_env(0);
  const auto& frame = probe->spec().frame;
  if (frame.layout != emu::PixelLayout::kPlanar && frame.channels != 1) {
    throw_invalid_argument("training needs a grayscale (stacked) observation");
  }
  m.arch = run_architecture(*probe, config_);
  m.milestone_names = emu::milestone_names(probe->spec().milestones);
  // A damaged or foreign checkpoint is refused before the envs, the dataset and the learner exist.
  std::vector<std::uint8_t> checkpoint;
  if (resume) {
    checkpoint = read_checkpoint(m);
    detail::check_run_state(checkpoint_path(), checkpoint, m.arch);
  }
  m.book.action_rng = Rng(config_.seed ^ 0xAC7ULL);
  m.book.expert_rng = Rng(config_.seed ^ 0xE4BE27ULL);

  std::shared_ptr<const expert::ExpertStateResetter> resetter;
  if (!m.hooks.expert_source && !config_.expert_path.empty()) {
    const auto dataset = expert::read_dataset(config_.expert_path);
    if (const std::string why =
            observation_mismatch(dataset.meta.preprocess, config_.preprocess, emu::innermost(*probe).spec().hud);
        !why.empty()) {
      throw_bad_input(config_.expert_path, "its observations were made with " + why +
                                               ": the expert's stacks would not be the agent's (re-record or "
                                               "re-solve it with this run's preprocessing)");
    }
    auto sampler = std::make_shared<expert::ExpertSampler>(
        dataset, expert::SamplerOptions{.gamma = config_.gamma, .clip_rewards = config_.clip_rewards},
        config_.expert_path);
    if (sampler->observation_spec().bytes() != frame.bytes()) {
      throw_bad_input(config_.expert_path, "expert observations do not match this run's preprocessing");
    }
    m.hooks.expert_source = std::make_unique<SamplerExpertSource>(std::move(sampler));
    if (config_.expert_state_resets) {
      resetter =
          std::make_shared<expert::ExpertStateResetter>(dataset, expert::StateResetOptions{}, config_.expert_path);
    }
  }
  if (ranks > 1 && m.hooks.expert_source) {
    m.hooks.expert_source = std::make_unique<RankSliceExpertSource>(std::move(m.hooks.expert_source), rank, ranks);
  }
  m.source = m.hooks.make_experience_source ? m.hooks.make_experience_source(m.config)
                                            : actor_pool_source(m, std::move(resetter));
  if (!m.source || m.source->num_envs() != m.local_envs || m.source->observation_bytes() != frame.bytes()) {
    throw_invalid_argument("the experience source must have num_envs (per rank) envs with this run's observations");
  }
  if (ranks > 1) m.source = std::make_unique<RankSource>(std::move(m.source), *m.ranks);

  const detail::ActionDraws draws{.skip_before = rank * m.local_envs, .skip_after = (ranks - 1 - rank) * m.local_envs};
  m.policy =
      std::make_unique<detail::InferencePolicy>(m.arch, m.local_envs, m.config.nn_threads, m.book.action_rng, draws);
  Rng init_rng(config_.seed);
  m.policy->network().init(init_rng);
  m.learner = std::make_unique<Learner>(m.arch, m.config, m.policy->network().params(), config_.seed ^ 0xF15E7ULL,
                                        m.learner_ranks.get());
  for (auto& r : m.rollouts) r.allocate(config_.rollout_steps, m.local_envs, m.source->observation_bytes());

  if (resume) {
    const auto path = checkpoint_path();
    detail::load_run_state(path, checkpoint, m.arch, *m.learner, *m.source, m.book, ranks);
    m.policy->network().set_params(m.learner->params());
    log_info("resumed " + path.string() + " at update " + std::to_string(m.book.update) + ", " +
             std::to_string(m.book.frames) + " frames");
  }
  m.policy->set_version(static_cast<std::uint64_t>(m.book.update));
  m.channel = std::make_unique<ParameterChannel>(m.policy->network().params(), m.policy->version());
}

Trainer::~Trainer() = default;

std::span<const float> Trainer::params() const noexcept { return impl_->learner->params(); }

void Trainer::save_checkpoint() const { impl_->save_checkpoint(); }

TrainProgress Trainer::run() {
  if (impl_->writes_files()) prepare_run_folder();
  detail::TrainingRun run(*impl_, stop_requested_, resuming_ ? impl_->book.update : -1);
  return run.run(breakdown_);
}

void Trainer::prepare_run_folder() const {
  std::filesystem::create_directories(config_.out_dir);
  if (const std::uintmax_t freed = remove_stale_temp_files(config_.out_dir); freed > 0) {
    log_info("removed " + std::to_string(freed) + " bytes of temp files left in " + config_.out_dir.string() +
             " by killed runs");
  }
  write_text_file_atomic(config_.out_dir / "config.json", train_config_json(config_));
}

}  // namespace xacktr::runtime
