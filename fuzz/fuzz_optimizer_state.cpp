// The first-order optimizers' state (runtime/optimizer.h stage_state of sgd and rmsprop, the
// optimizer part of their run checkpoints); the first input byte picks which. A rejected blob
// leaves the state unchanged; an accepted one is what save_state writes back, and a step from it
// with a finite gradient keeps every parameter finite.
#include <algorithm>
#include <cmath>

#include "fuzz_support.h"
#include "xacktr/core/binary_io.h"
#include "xacktr/core/rng.h"
#include "xacktr/runtime/optimizer.h"

namespace {

using namespace xacktr;

struct Fixture {
  explicit Fixture(runtime::OptimizerKind kind) : net(fuzz::small_architecture()) {
    Rng init(3);
    net.init(init);
    params.assign(net.params().begin(), net.params().end());
    runtime::TrainConfig config;
    config.optimizer = kind;
    opt = runtime::make_optimizer(config, net.layout(), 1);
    grads.assign(params.size(), 0.01F);
    (void)opt->step(net, grads);  // a state that is not the initial one
    net.set_params(params);
    state = save();
  }
  [[nodiscard]] std::vector<std::uint8_t> save() const {
    std::vector<std::uint8_t> out;
    ByteWriter w(out);
    opt->save_state(w);
    return out;
  }
  nn::Network net;
  std::vector<float> params;
  std::vector<float> grads;
  std::unique_ptr<runtime::Optimizer> opt;
  std::vector<std::uint8_t> state;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Fixture sgd(runtime::OptimizerKind::kSgd);
  static Fixture rmsprop(runtime::OptimizerKind::kRmsprop);
  if (size == 0) return 0;
  Fixture& f = (data[0] & 1U) != 0 ? rmsprop : sgd;
  const std::span<const std::uint8_t> blob(data + 1, size - 1);
  ByteReader reader(blob, "fuzz optimizer state");
  std::function<void()> commit;
  if (!fuzz::accepted("fuzz_optimizer_state", [&] { commit = f.opt->stage_state(reader); })) {
    fuzz::check(f.save() == f.state, "fuzz_optimizer_state", "a rejected state changed the optimizer");
    return 0;
  }
  commit();
  fuzz::check_same_bytes(f.save(), blob.first(reader.position()), "fuzz_optimizer_state",
                         "an accepted state is not what save_state writes back");
  (void)f.opt->step(f.net, f.grads);
  const auto p = f.net.params();
  fuzz::check(std::all_of(p.begin(), p.end(), [](float v) { return std::isfinite(v); }), "fuzz_optimizer_state",
              "a step from an accepted state made a parameter non-finite");
  ByteReader original(f.state, "fixture");
  f.opt->stage_state(original)();
  f.net.set_params(f.params);
  return 0;
}
