// The run checkpoint (TRUN, runtime/src/train_checkpoint.h) fixture shared by fuzz_run_state and
// fuzz_seeds: the parts a Trainer resumes into, small (2 maze envs at 36x36, fc 32), so that one
// load is a few milliseconds.
#pragma once

#include <memory>
#include <vector>

#include "train_checkpoint.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/registry.h"
#include "xacktr/runtime/actor_pool_source.h"
#include "xacktr/runtime/learner.h"
#include "xacktr/runtime/run_model.h"

namespace xacktr::fuzz {

struct RunStateFixture {
  runtime::TrainConfig config;
  nn::Architecture arch;
  std::unique_ptr<runtime::Learner> learner;
  std::unique_ptr<runtime::ActorPoolSource> source;
  runtime::detail::RunBook book;

  [[nodiscard]] std::vector<std::uint8_t> state() const {
    return runtime::detail::run_state_bytes(arch, *learner, *source, book, 1);
  }
};

inline std::unique_ptr<RunStateFixture> make_run_state_fixture() {
  auto f = std::make_unique<RunStateFixture>();
  runtime::TrainConfig& c = f->config;
  c.env = "maze:my-way-home-very-sparse";
  c.num_envs = 2;
  c.rollout_steps = 2;
  c.preprocess.width = 36;
  c.preprocess.height = 36;
  c.fc_units = 32;
  c.nn_threads = 1;
  std::vector<std::unique_ptr<emu::Env>> envs;
  for (int i = 0; i < c.num_envs; ++i) envs.push_back(emu::make_preprocessed(emu::make_env(c.env), c.preprocess));
  f->arch = runtime::run_architecture(*envs.front(), c);
  nn::Network net(f->arch);
  Rng init(3);
  net.init(init);
  f->learner = std::make_unique<runtime::Learner>(f->arch, c, net.params(), 7);
  f->source = std::make_unique<runtime::ActorPoolSource>(
      std::move(envs), runtime::ActorPoolSourceOptions{.actor_threads = 0, .seed = 1, .frame_skip = 4});
  f->book.update = 3;
  f->book.frames = 48;
  f->book.episodes = 1;
  f->book.recent_returns = {0.5};
  f->book.action_rng = Rng(11);
  f->book.expert_rng = Rng(12);
  return f;
}

}  // namespace xacktr::fuzz
