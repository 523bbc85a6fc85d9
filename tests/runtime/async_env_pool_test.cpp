#include "xacktr/runtime/async_env_pool.h"

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "fake_env.h"
#include "xacktr/core/error.h"
#include "xacktr/core/hash.h"
#include "xacktr/emu/preprocess.h"
#include "xacktr/emu/wrapper.h"
#include "xacktr/runtime/actor_pool.h"

namespace xacktr::runtime {
namespace {

// Sleeps `delay` in every step (a slow env), or throws at step `fail_at` (a failing one).
class Uneven final : public emu::EnvWrapper {
 public:
  Uneven(std::unique_ptr<emu::Env> inner, std::chrono::milliseconds delay, int fail_at = -1)
      : EnvWrapper(std::move(inner), "uneven"), delay_(delay), fail_at_(fail_at) {}
  emu::StepResult step(int action) override {
    if (++steps_ == fail_at_) throw Error(ErrorKind::kInternal, "env broke at step " + std::to_string(steps_));
    if (delay_.count() > 0) std::this_thread::sleep_for(delay_);
    return EnvWrapper::step(action);
  }

 private:
  std::chrono::milliseconds delay_;
  int fail_at_;
  int steps_ = 0;
};

std::unique_ptr<emu::Env> make_env(int i, std::chrono::milliseconds delay = {}, int fail_at = -1) {
  emu::PreprocessConfig c;
  c.width = 8;
  c.height = 6;
  auto core = std::make_unique<Uneven>(std::make_unique<testing::FakeEnv>(16, 12, 5 + 2 * i, 0), delay, fail_at);
  return emu::make_preprocessed(std::move(core), c);
}

std::vector<std::unique_ptr<emu::Env>> make_envs(int n) {
  std::vector<std::unique_ptr<emu::Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(make_env(i));
  return envs;
}

// What one env showed, step by step: observation hash, reward, done.
using Trace = std::vector<std::tuple<std::uint64_t, float, int>>;

int action_of(int env, std::size_t step) { return static_cast<int>((env + 3 * step) % 4); }

// Drives the pool for `rounds` recv()s, sending each returned env its next action.
std::map<int, Trace> drive(AsyncEnvPool& pool, int rounds, std::vector<int>* returned = nullptr) {
  std::map<int, Trace> traces;
  pool.reset();
  for (int r = 0; r < rounds; ++r) {
    const ReadyBatch& b = pool.recv();
    EXPECT_EQ(b.env_ids.size(), static_cast<std::size_t>(pool.batch_size()));
    std::set<int> distinct(b.env_ids.begin(), b.env_ids.end());
    EXPECT_EQ(distinct.size(), b.env_ids.size());
    std::vector<int> actions;
    for (std::size_t k = 0; k < b.env_ids.size(); ++k) {
      const int id = b.env_ids[k];
      Trace& t = traces[id];
      t.emplace_back(hash64(b.observations.subspan(k * pool.observation_bytes(), pool.observation_bytes())),
                     b.rewards[k], b.dones[k]);
      actions.push_back(action_of(id, t.size() - 1));
      if (returned != nullptr) returned->push_back(id);
    }
    pool.send(actions, b.env_ids);
  }
  return traces;
}

// The same env alone, fed the actions drive() sent it: what it must have shown.
Trace replay_alone(int i, std::uint64_t seed, std::size_t length) {
  auto env = make_env(i);
  std::int64_t episode = 0;
  env->reset(episode_seed(seed, i, episode));
  Trace t;
  t.emplace_back(hash64(env->frame().bytes()), 0.0F, 0);
  while (t.size() < length) {
    const emu::StepResult r = env->step(action_of(i, t.size() - 1));
    if (r.terminal) env->reset(episode_seed(seed, i, ++episode));
    t.emplace_back(hash64(env->frame().bytes()), r.reward, r.terminal ? 1 : 0);
  }
  return t;
}

TEST(AsyncEnvPool, EveryEnvFollowsItsOwnActionsWhateverTheBatchingAndThreads) {
  for (const int threads : {1, 3}) {
    AsyncEnvPool pool(make_envs(6), {.threads = threads, .seed = 21, .batch_size = 2});
    const auto traces = drive(pool, 60);
    ASSERT_EQ(traces.size(), 6U);
    std::size_t total = 0;
    for (const auto& [id, trace] : traces) {
      EXPECT_EQ(trace, replay_alone(id, 21, trace.size())) << "env " << id << ", " << threads << " threads";
      total += trace.size();
    }
    EXPECT_EQ(total, 120U);  // 60 batches of 2
  }
}

TEST(AsyncEnvPool, ReportsFinishedEpisodesWithTheirLengths) {
  AsyncEnvPool pool(make_envs(3), {.threads = 2, .seed = 1, .batch_size = 3});
  pool.reset();
  int episodes = 0;
  for (int r = 0; r < 20; ++r) {
    const ReadyBatch& b = pool.recv();
    for (const auto& e : b.episodes) {
      ++episodes;
      EXPECT_EQ(e.length_steps, (5 + 2 * e.env_index + 3) / 4);  // frame skip 4 over 5 + 2i raw steps
    }
    std::vector<int> actions(b.env_ids.size(), 1);
    pool.send(actions, b.env_ids);
  }
  EXPECT_GT(episodes, 3);
}

TEST(AsyncEnvPool, ASlowEnvDoesNotHoldUpTheOthers) {
  std::vector<std::unique_ptr<emu::Env>> envs;
  envs.push_back(make_env(0, std::chrono::milliseconds(300)));
  for (int i = 1; i < 4; ++i) envs.push_back(make_env(i));
  AsyncEnvPool pool(std::move(envs), {.threads = 2, .seed = 3, .batch_size = 2});
  pool.reset();
  for (int r = 0; r < 2; ++r) {  // the 4 first observations
    const ReadyBatch& b = pool.recv();
    pool.send(std::vector<int>(2, 0), b.env_ids);
  }
  // Env 0 sleeps 300 ms in its step; the other worker steps envs 1-3 meanwhile.
  const ReadyBatch& b = pool.recv();
  EXPECT_NE(b.env_ids[0], 0);
  EXPECT_NE(b.env_ids[1], 0);
}

TEST(AsyncEnvPool, RefusesMisuseAndPassesOnAWorkerFailure) {
  AsyncEnvPool pool(make_envs(4), {.threads = 2, .seed = 3, .batch_size = 2});
  pool.reset();
  const ReadyBatch& b = pool.recv();
  const std::vector<int> ids(b.env_ids.begin(), b.env_ids.end());
  const std::vector<int> two_actions{0, 0};
  EXPECT_THROW(pool.send({std::vector<int>{9}}, {std::vector<int>{ids[0]}}), Error);  // action out of range
  pool.send(two_actions, ids);
  EXPECT_THROW(pool.send(std::vector<int>{0}, std::vector<int>{ids[0]}), Error);  // already queued
  (void)pool.recv();
  (void)pool.recv();
  EXPECT_THROW((void)pool.recv(), Error);  // nothing in flight: it would wait forever
  EXPECT_THROW(AsyncEnvPool(make_envs(2), {.threads = 1, .batch_size = 3}), Error);

  std::vector<std::unique_ptr<emu::Env>> envs;
  envs.push_back(make_env(0, {}, 2));
  envs.push_back(make_env(1));
  AsyncEnvPool failing(std::move(envs), {.threads = 1, .seed = 1, .batch_size = 2});
  failing.reset();
  try {
    for (int r = 0; r < 10; ++r) {
      const ReadyBatch& f = failing.recv();
      failing.send(std::vector<int>(2, 0), f.env_ids);
    }
    FAIL() << "the failing env's error was not passed on";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("env broke at step 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)failing.recv(), Error);
  EXPECT_THROW(failing.reset(), Error);
}

}  // namespace
}  // namespace xacktr::runtime
