// The fixture of the 6502 unit tests (m6502_test.cpp, m6502_ops_test.cpp,
// m6502_interrupt_test.cpp): a program at $0200 on a flat RAM bus, and the P flag bits.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>

#include "xacktr/emu/m6502.h"

namespace xacktr::emu::testing {

inline constexpr std::uint8_t kC = 0x01, kZ = 0x02, kI = 0x04, kD = 0x08, kB = 0x10, kU = 0x20, kV = 0x40, kN = 0x80;

// A program at $0200 on a flat RAM bus. The fixture owns the 64 KiB (gtest allocates it).
class M6502Test : public ::testing::Test {
 protected:
  M6502Test() {
    st().pc = 0x0200;
    st().s = 0xFD;
    st().p = kU;  // all flags clear, interrupts enabled
  }
  void poke(std::uint16_t addr, std::initializer_list<std::uint8_t> bytes) {
    for (std::uint8_t b : bytes) bus.ram[addr++] = b;
  }
  void program(std::initializer_list<std::uint8_t> bytes) { poke(0x0200, bytes); }
  void vector(std::uint16_t at, std::uint16_t target) {
    bus.ram[at] = target & 0xFF;
    bus.ram[at + 1] = target >> 8;
  }
  M6502State& st() { return cpu.state(); }
  bool flag(std::uint8_t f) { return (st().p & f) != 0; }

  FlatMemoryBus bus;
  M6502<FlatMemoryBus> cpu{bus};
};

}  // namespace xacktr::emu::testing
