// The expert dataset reader (expert/dataset_io.h): an accepted file is a consistent dataset that
// encodes back to the same bytes and decodes to an equal dataset.
#include "fuzz_support.h"
#include "xacktr/expert/dataset_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  const std::vector<std::uint8_t> bytes = fuzz::repair_checksums({data, size});
  expert::ExpertDataset dataset;
  if (!fuzz::accepted("fuzz_expert_dataset", [&] { dataset = expert::decode_dataset(bytes, "fuzz.xexp"); })) return 0;
  const std::vector<std::uint8_t> again = expert::encode_dataset(dataset);
  fuzz::check_same_bytes(again, bytes, "fuzz_expert_dataset", "an accepted file does not encode back to its bytes");
  fuzz::check(expert::decode_dataset(again, "again") == dataset, "fuzz_expert_dataset", "decode(encode(d)) != d");
  return 0;
}
