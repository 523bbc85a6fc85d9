// The cartridge loader (emu/cartridge.h): an accepted file is a valid cartridge that serializes
// back to the same bytes and parses to an equal cartridge.
#include "fuzz_support.h"
#include "xacktr/emu/cartridge.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xacktr;
  const std::vector<std::uint8_t> bytes = fuzz::repair_checksums({data, size});
  emu::Cartridge cart;
  if (!fuzz::accepted("fuzz_cartridge", [&] { cart = emu::parse_cartridge(bytes, "fuzz.xcart"); })) return 0;
  fuzz::check(emu::cartridge_problem(cart).empty(), "fuzz_cartridge", "accepted an invalid cartridge");
  const std::vector<std::uint8_t> again = emu::serialize_cartridge(cart);
  fuzz::check_same_bytes(again, bytes, "fuzz_cartridge", "an accepted file does not serialize back to its bytes");
  fuzz::check(emu::parse_cartridge(again, "again") == cart, "fuzz_cartridge", "parse(serialize(c)) != c");
  return 0;
}
