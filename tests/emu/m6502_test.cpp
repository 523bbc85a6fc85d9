// Hand-checked unit tests of the 6502 core (emu/m6502.h): reset and state, loads, stores,
// ADC and SBC (binary and NMOS decimal). Further groups: m6502_ops_test.cpp,
// m6502_interrupt_test.cpp.
#include "xacktr/emu/m6502.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <utility>
#include <vector>

#include "m6502_fixture.h"

namespace xacktr::emu {
namespace {

using testing::kC;
using testing::kD;
using testing::kI;
using testing::kN;
using testing::kU;
using testing::kV;
using testing::kZ;
using testing::M6502Test;

// ---------------------------------------------------------------- reset, state

TEST_F(M6502Test, ResetReadsVectorSetsIAndTakesSevenCycles) {
  M6502<FlatMemoryBus> fresh(bus);
  vector(0xFFFC, 0x8123);
  fresh.state().p = kU | kD;
  fresh.state().jammed = true;
  fresh.state().nmi_pending = true;
  fresh.reset();
  EXPECT_EQ(fresh.state().pc, 0x8123);
  EXPECT_EQ(fresh.state().s, 0xFD);          // power-on S = 0, reset subtracts 3
  EXPECT_EQ(fresh.state().p, kU | kD | kI);  // D is not cleared on the NMOS chip
  EXPECT_EQ(fresh.state().cycles, 7U);
  EXPECT_FALSE(fresh.state().jammed);
  EXPECT_FALSE(fresh.state().nmi_pending);
}

TEST_F(M6502Test, StateHasNoPaddingAndReservedBytesStayZero) {
  program({0xA9, 0x01, 0x00});
  vector(0xFFFE, 0x0300);
  cpu.run_until(100);
  for (std::uint8_t b : st().reserved) EXPECT_EQ(b, 0);
  EXPECT_EQ(sizeof(M6502State), 24U);
}

// ---------------------------------------------------------------- loads

TEST_F(M6502Test, LdaAllModesCyclesAndFlags) {
  st().x = 0x05;
  st().y = 0x10;
  poke(0x0010, {0x80});        // zp
  poke(0x0004, {0x00});        // zp,X wraps: $FF + 5 = $04
  poke(0x1234, {0x7F});        // abs
  poke(0x1239, {0x01});        // abs,X no crossing
  poke(0x1304, {0x02});        // abs,X crossing $12FF + 5
  poke(0x12F5, {0x03});        // abs,Y no crossing
  poke(0x1300, {0x04});        // abs,Y crossing ($12F0 + $10)
  poke(0x0025, {0x00, 0x40});  // (zp,X) pointer at $20 + 5 -> $4000
  poke(0x4000, {0x05});
  poke(0x00FF, {0x50});  // (zp),Y pointer at $FF, high byte from $00
  poke(0x0000, {0x60});  // -> $6050 + $10 = $6060 (no crossing)
  poke(0x6060, {0x06});
  poke(0x0030, {0xF8, 0x70});  // (zp),Y $70F8 + $10 = $7108 (crossing)
  poke(0x7108, {0x07});
  program({0xA9, 0x00,        // LDA #0       2  Z
           0xA5, 0x10,        // LDA $10      3  N
           0xB5, 0xFF,        // LDA $FF,X    4  Z (wrap)
           0xAD, 0x34, 0x12,  // LDA $1234    4
           0xBD, 0x34, 0x12,  // LDA $1234,X  4
           0xBD, 0xFF, 0x12,  // LDA $12FF,X  5
           0xB9, 0xE5, 0x12,  // LDA $12E5,Y  4
           0xB9, 0xF0, 0x12,  // LDA $12F0,Y  5
           0xA1, 0x20,        // LDA ($20,X)  6
           0xB1, 0xFF,        // LDA ($FF),Y  5
           0xB1, 0x30});      // LDA ($30),Y  6
  struct Expect {
    int cycles;
    std::uint8_t a;
  };
  const Expect expected[] = {{2, 0x00}, {3, 0x80}, {4, 0x00}, {4, 0x7F}, {4, 0x01}, {5, 0x02},
                             {4, 0x03}, {5, 0x04}, {6, 0x05}, {5, 0x06}, {6, 0x07}};
  for (const Expect& e : expected) {
    const std::uint16_t pc = st().pc;
    EXPECT_EQ(cpu.step(), e.cycles) << "at $" << std::hex << pc;
    EXPECT_EQ(st().a, e.a) << "at $" << std::hex << pc;
    EXPECT_EQ(flag(kZ), e.a == 0) << "at $" << std::hex << pc;
    EXPECT_EQ(flag(kN), (e.a & 0x80) != 0) << "at $" << std::hex << pc;
  }
}

TEST_F(M6502Test, LdxLdyIndexedModes) {
  st().x = 0x02;
  st().y = 0x03;
  poke(0x0001, {0x91});       // LDX $FE,Y wraps to $01
  poke(0x0102, {0x93});       // LDX $00FF,Y: $00FF + 3 crosses into page 1
  poke(0x0000, {0x00});       // LDY $FE,X wraps to $00
  poke(0x2001, {0x94});       // LDY $1FFF,X crosses
  program({0xB6, 0xFE,        // LDX $FE,Y    4
           0xBE, 0xFF, 0x00,  // LDX $00FF,Y  5
           0xA2, 0x02,        // LDX #2       2 (restore X for LDY abs,X)
           0xB4, 0xFE,        // LDY $FE,X    4  Z
           0xBC, 0xFF, 0x1F,  // LDY $1FFF,X  5
           0xA0, 0x00,        // LDY #0       2  Z
           0xA6, 0x01,        // LDX $01      3
           0xAC, 0x01, 0x20,  // LDY $2001    4
           0xAE, 0x02, 0x01,  // LDX $0102    4
           0xA4, 0x01});      // LDY $01      3
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_EQ(st().x, 0x91);
  EXPECT_TRUE(flag(kN));
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_EQ(st().x, 0x93);
  EXPECT_EQ(cpu.step(), 2);
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_EQ(st().y, 0x00);
  EXPECT_TRUE(flag(kZ));
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_EQ(st().y, 0x94);
  EXPECT_EQ(cpu.step(), 2);
  EXPECT_TRUE(flag(kZ));
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_EQ(st().x, 0x91);
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_EQ(st().y, 0x94);
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_EQ(st().x, 0x93);
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_EQ(st().y, 0x91);
}

// ---------------------------------------------------------------- stores

TEST_F(M6502Test, StoresAllModesFixedCyclesNoFlags) {
  st().a = 0x00;  // storing zero must not set Z
  st().x = 0x05;
  st().y = 0x10;
  st().p = kU | kN;
  poke(0x0025, {0x00, 0x40});  // ($20,X) -> $4000
  poke(0x0030, {0xF8, 0x70});  // ($30),Y -> $7108 (crossing)
  for (std::uint16_t a :
       {0x0010, 0x0004, 0x1234, 0x1304, 0x1300, 0x4000, 0x7108, 0x0011, 0x0021, 0x0012, 0x0003, 0x3000, 0x3001, 0x3005})
    bus.ram[a] = 0xEE;
  program({0x85, 0x10,          // STA $10      3
           0x95, 0xFF,          // STA $FF,X    4 (wraps to $04)
           0x8D, 0x34, 0x12,    // STA $1234    4
           0x9D, 0xFF, 0x12,    // STA $12FF,X  5 (crossing: still 5)
           0x99, 0xF0, 0x12,    // STA $12F0,Y  5 (crossing)
           0x81, 0x20,          // STA ($20,X)  6
           0x91, 0x30,          // STA ($30),Y  6
           0x86, 0x11,          // STX $11      3
           0x96, 0x11,          // STX $11,Y    4 -> $21
           0x84, 0x12,          // STY $12      3
           0x94, 0xFE,          // STY $FE,X    4 -> $03
           0x8E, 0x00, 0x30,    // STX $3000    4
           0x8C, 0x01, 0x30,    // STY $3001    4
           0x9D, 0x00, 0x30});  // STA $3000,X  5 (no crossing)
  for (int cycles : {3, 4, 4, 5, 5, 6, 6, 3, 4, 3, 4, 4, 4, 5}) EXPECT_EQ(cpu.step(), cycles);
  for (std::uint16_t a : {0x0010, 0x0004, 0x1234, 0x1304, 0x1300, 0x4000, 0x7108})
    EXPECT_EQ(bus.ram[a], 0x00) << std::hex << a;
  EXPECT_EQ(bus.ram[0x0011], 0x05);
  EXPECT_EQ(bus.ram[0x0021], 0x05);
  EXPECT_EQ(bus.ram[0x0012], 0x10);
  EXPECT_EQ(bus.ram[0x0003], 0x10);
  EXPECT_EQ(bus.ram[0x3000], 0x05);
  EXPECT_EQ(bus.ram[0x3001], 0x10);
  EXPECT_EQ(bus.ram[0x3005], 0x00);
  EXPECT_EQ(st().p, kU | kN);
}

// ---------------------------------------------------------------- ADC / SBC

struct AluCase {
  std::uint8_t a, m;
  bool carry_in;
  std::uint8_t result;
  std::uint8_t flags;  // expected N V Z C (other bits ignored)
};

class M6502AluTest : public M6502Test {
 protected:
  void check(std::uint8_t opcode, bool decimal, const AluCase& c) {
    st().pc = 0x0200;
    st().a = c.a;
    st().p = static_cast<std::uint8_t>(kU | (decimal ? kD : 0) | (c.carry_in ? kC : 0));
    program({opcode, c.m});
    EXPECT_EQ(cpu.step(), 2);
    const auto where = ::testing::Message() << std::hex << "op $" << int{opcode} << (decimal ? " D " : " ") << "$"
                                            << int{c.a} << ", $" << int{c.m} << ", C=" << c.carry_in;
    EXPECT_EQ(st().a, c.result) << where;
    EXPECT_EQ(st().p & (kN | kV | kZ | kC), c.flags) << where;
    EXPECT_EQ(flag(kD), decimal) << where;
  }
};

TEST_F(M6502AluTest, AdcBinary) {
  const AluCase cases[] = {
      {0x50, 0x10, false, 0x60, 0},      {0x50, 0x50, false, 0xA0, kN | kV},      {0x50, 0x90, false, 0xE0, kN},
      {0x50, 0xD0, false, 0x20, kC},     {0xD0, 0x90, false, 0x60, kV | kC},      {0xFF, 0x00, true, 0x00, kZ | kC},
      {0x7F, 0x00, true, 0x80, kN | kV}, {0x80, 0x80, false, 0x00, kZ | kV | kC}, {0x01, 0x01, true, 0x03, 0},
  };
  for (const AluCase& c : cases) check(0x69, false, c);
}

TEST_F(M6502AluTest, SbcBinary) {
  const AluCase cases[] = {
      {0x50, 0xF0, true, 0x60, 0},       {0x50, 0xB0, true, 0xA0, kN | kV}, {0xD0, 0x70, true, 0x60, kV | kC},
      {0x00, 0x01, true, 0xFF, kN},      {0x05, 0x05, true, 0x00, kZ | kC}, {0x05, 0x04, false, 0x00, kZ | kC},
      {0x80, 0x01, true, 0x7F, kV | kC},
  };
  for (const AluCase& c : cases) check(0xE9, false, c);
}

// NMOS decimal ADC: Z from the binary sum, N and V from the sum before the high-digit fix-up.
TEST_F(M6502AluTest, AdcDecimalNmosFlags) {
  const AluCase cases[] = {
      {0x15, 0x27, false, 0x42, 0},             // plain BCD with a low-digit carry
      {0x99, 0x01, false, 0x00, kN | kC},       // result 00 but Z clear (binary $9A), N set
      {0x79, 0x00, true, 0x80, kN | kV},        // 79 + 0 + 1 = 80: V and N set
      {0x50, 0x50, false, 0x00, kN | kV | kC},  // 50 + 50 = 100
      {0x80, 0x80, false, 0x60, kZ | kV | kC},  // Z set because the binary sum is $00
      {0x09, 0x01, true, 0x11, 0},
      {0x58, 0x46, true, 0x05, kN | kV | kC},  // 58 + 46 + 1 = 105; intermediate $A5
  };
  for (const AluCase& c : cases) check(0x69, true, c);
}

// NMOS decimal SBC: every flag from the binary subtraction, A BCD-adjusted.
TEST_F(M6502AluTest, SbcDecimalBinaryFlags) {
  const AluCase cases[] = {
      {0x42, 0x15, true, 0x27, kC},                                     // binary $2D
      {0x00, 0x01, true, 0x99, kN},                                     // binary $FF, borrow
      {0x20, 0x01, false, 0x18, kC},                                    // with borrow in; binary $1E
      {0x80, 0x01, true, 0x79, kV | kC},                                // binary $7F overflows
      {0x46, 0x46, true, 0x00, kZ | kC}, {0x12, 0x21, true, 0x91, kN},  // binary $F1
  };
  for (const AluCase& c : cases) check(0xE9, true, c);
}

// The decimal results for every input (invalid BCD digits included) against a second, nibble-carry
// formulation of the NMOS behaviour: low digit corrected by +6 when above 9, N and V taken from the
// sum before the high digit's +$60, C when that corrected sum exceeds $FF; SBC corrects with -6 /
// -$60 on digit borrows and keeps the binary flags.
TEST_F(M6502Test, DecimalAdcSbcExhaustiveAgainstNibbleFormulation) {
  int mismatches = 0;
  for (int a = 0; a < 256; ++a) {
    for (int m = 0; m < 256; ++m) {
      for (int c = 0; c < 2; ++c) {
        unsigned lo = (a & 0x0F) + (m & 0x0F) + c;
        if (lo > 9) lo += 6;
        unsigned sum = (lo & 0x0F) + (a & 0xF0) + (m & 0xF0) + (lo > 0x0F ? 0x10 : 0);
        std::uint8_t want_p = kU | kD;
        if (sum & 0x80) want_p |= kN;
        if (((a ^ sum) & 0x80) != 0 && ((a ^ m) & 0x80) == 0) want_p |= kV;
        if (((a + m + c) & 0xFF) == 0) want_p |= kZ;
        if ((sum & 0x1F0) > 0x90) sum += 0x60;
        if ((sum & 0xFF0) > 0xF0) want_p |= kC;
        const auto want_adc = static_cast<std::uint8_t>(sum);

        const int borrow = 1 - c;
        const unsigned bin = static_cast<unsigned>(a - m - borrow) & 0xFFFF;
        const int lo_diff = (a & 0x0F) - (m & 0x0F) - borrow;
        int diff = (lo_diff & 0x10) ? (((lo_diff - 6) & 0x0F) | ((a & 0xF0) - (m & 0xF0) - 0x10))
                                    : ((lo_diff & 0x0F) | ((a & 0xF0) - (m & 0xF0)));
        if (diff & 0x100) diff -= 0x60;
        std::uint8_t want_sbc_p = kU | kD;
        if (bin & 0x80) want_sbc_p |= kN;
        if (((a ^ bin) & 0x80) != 0 && ((a ^ m) & 0x80) != 0) want_sbc_p |= kV;
        if ((bin & 0xFF) == 0) want_sbc_p |= kZ;
        if (bin < 0x100) want_sbc_p |= kC;
        const auto want_sbc = static_cast<std::uint8_t>(diff);

        for (const bool sbc : {false, true}) {
          st().pc = 0x0200;
          st().a = static_cast<std::uint8_t>(a);
          st().p = static_cast<std::uint8_t>(kU | kD | c);
          program({static_cast<std::uint8_t>(sbc ? 0xE9 : 0x69), static_cast<std::uint8_t>(m)});
          cpu.step();
          const std::uint8_t want_a = sbc ? want_sbc : want_adc;
          const std::uint8_t want_flags = sbc ? want_sbc_p : want_p;
          if (st().a != want_a || st().p != want_flags) {
            if (++mismatches <= 10) {
              ADD_FAILURE() << std::hex << (sbc ? "SBC" : "ADC") << " $" << a << ", $" << m << ", C=" << c
                            << ": got A=$" << int{st().a} << " P=$" << int{st().p} << ", want A=$" << int{want_a}
                            << " P=$" << int{want_flags};
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST_F(M6502Test, AdcSbcMemoryModesUseDecimalToo) {
  poke(0x0040, {0x27});
  st().a = 0x15;
  st().p = kU | kD;
  program({0x65, 0x40,          // ADC $40
           0xED, 0x40, 0x00});  // SBC $0040 (C=0 after the ADC: borrow)
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_EQ(st().a, 0x42);
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_EQ(st().a, 0x14);  // 42 - 27 - 1
  EXPECT_TRUE(flag(kC));
}

}  // namespace
}  // namespace xacktr::emu
