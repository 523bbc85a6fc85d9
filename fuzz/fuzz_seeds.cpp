// Writes the seed corpora of the fuzz/ harnesses from real content: `fuzz_seeds OUT_DIR` makes
// OUT_DIR/<harness>/ for every harness. The built cartridges, the shipped maze level and the
// shipped configs as they are; snapshots of the fixtures at several points of play; a recorded
// expert dataset; a network checkpoint; K-FAC states before and after the first preconditioner.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "run_state_fixture.h"
#include "xacktr/core/file_io.h"
#include "xacktr/core/rng.h"
#include "xacktr/emu/action_list.h"
#include "xacktr/expert/dataset_io.h"
#include "xacktr/expert/recorder.h"
#include "xacktr/expert/replay.h"
#include "xacktr/nn/checkpoint.h"
#include "xacktr/runtime/optimizer.h"
#include "xacktr/runtime/train_config.h"

namespace fs = std::filesystem;
using namespace xacktr;

namespace {

void put(const fs::path& dir, const std::string& name, std::span<const std::uint8_t> bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}
void put_text(const fs::path& dir, const std::string& name, std::string_view text) {
  put(dir, name, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

void env_seeds(const fs::path& dir, std::unique_ptr<emu::Env> (*make)()) {
  for (const int steps : {0, 25, 200}) {
    auto env = make();
    fuzz::play(*env, steps, 11);
    put(dir, "played-" + std::to_string(steps), env->snapshot());
  }
}

std::vector<std::uint8_t> dataset_bytes() {
  emu::PreprocessConfig pre;
  pre.width = 20;
  pre.height = 16;
  expert::Recorder recorder(expert::make_meta("maze:my-way-home-very-sparse", {}, pre));
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    recorder.begin_episode(seed, "fuzz seed");
    for (int s = 0; s < 15 && !recorder.episode_over(); ++s) recorder.step(static_cast<int>((seed + s) % 3));
    recorder.keep();
  }
  return expert::encode_dataset(recorder.dataset());
}

// sgd (first byte 0) and rmsprop (1) states after two steps of a fixed gradient.
void optimizer_seeds(const fs::path& dir) {
  for (const auto kind : {runtime::OptimizerKind::kSgd, runtime::OptimizerKind::kRmsprop}) {
    nn::Network net(fuzz::small_architecture());
    Rng init(3);
    net.init(init);
    runtime::TrainConfig config;
    config.optimizer = kind;
    auto opt = runtime::make_optimizer(config, net.layout(), 1);
    const std::vector<float> grads(net.params().size(), 0.01F);
    for (int u = 0; u < 2; ++u) (void)opt->step(net, grads);
    std::vector<std::uint8_t> bytes{static_cast<std::uint8_t>(kind == runtime::OptimizerKind::kRmsprop ? 1 : 0)};
    ByteWriter w(bytes);
    opt->save_state(w);
    put(dir, runtime::to_string(kind), bytes);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (const auto& e : fs::directory_iterator(XACKTR_FUZZ_CART_DIR)) {
    if (e.path().extension() != ".xcart") continue;
    put(out / "fuzz_cartridge", e.path().filename().string(), read_file(e.path()));
    put(out / "fuzz_format_header", e.path().filename().string(), read_file(e.path()));
  }
  put(out / "fuzz_maze_level", "my-way-home.maze",
      read_file(fs::path(XACKTR_FUZZ_SOURCE_DIR) / "roms-free-levels/mazes/my-way-home.maze"));
  env_seeds(out / "fuzz_console_snapshot", fuzz::console_env);
  env_seeds(out / "fuzz_maze_snapshot", fuzz::maze_env);
  env_seeds(out / "fuzz_wrapper_snapshot", fuzz::wrapped_env);
  put(out / "fuzz_format_header", "wrapped-snapshot", fuzz::wrapped_env()->snapshot());
  put(out / "fuzz_expert_dataset", "recorded.xexp", dataset_bytes());
  nn::Network net(fuzz::small_architecture());
  Rng rng(5);
  net.init(rng);
  const std::vector<nn::CheckpointSection> sections = {{"counters", {1, 2, 3, 4}}, {"empty", {}}};
  put(out / "fuzz_nn_checkpoint", "small.xckpt", nn::encode_checkpoint(net, sections));
  put(out / "fuzz_run_state", "fixture.xckpt", fuzz::make_run_state_fixture()->state());
  optimizer_seeds(out / "fuzz_optimizer_state");
  for (const int updates : {0, 1, 3, 5}) {
    put(out / "fuzz_kfac_state", "after-" + std::to_string(updates), fuzz::kfac_state(*fuzz::trained_kfac(updates)));
  }
  for (const auto& e : fs::recursive_directory_iterator(fs::path(XACKTR_FUZZ_SOURCE_DIR) / "configs")) {
    if (e.path().extension() == ".json")
      put(out / "fuzz_train_config", e.path().filename().string(), read_file(e.path()));
  }
  put_text(out / "fuzz_train_config", "complete.json", runtime::train_config_json(runtime::TrainConfig{}));
  const emu::EnvSpec spec = fuzz::console_env()->spec();
  put_text(out / "fuzz_action_list", "mixed.actions",
           "# walk right, jump\n3\nRIGHT\n  RIGHTFIRE  # jump right\n\n0\r\n17\n" +
               emu::format_action_list({1, 2, 4, 5}, spec));
  std::printf("fuzz_seeds: corpora written to %s\n", out.c_str());
  return 0;
}
