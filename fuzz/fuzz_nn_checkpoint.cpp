// The network checkpoint reader (nn/checkpoint.h): an accepted file builds its network, and that
// network with the file's sections encodes back to the same bytes.
#include "fuzz_support.h"
#include "xacktr/nn/checkpoint.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  const std::vector<std::uint8_t> bytes = fuzz::repair_checksums({data, size});
  nn::Checkpoint ckpt;
  if (!fuzz::accepted("fuzz_nn_checkpoint", [&] { ckpt = nn::decode_checkpoint(bytes, "fuzz.xckpt"); })) return 0;
  nn::Network net(ckpt.architecture);
  net.set_params(ckpt.params);
  const std::vector<std::uint8_t> again = nn::encode_checkpoint(net, ckpt.sections);
  fuzz::check_same_bytes(again, bytes, "fuzz_nn_checkpoint", "an accepted file does not encode back to its bytes");
  return 0;
}
