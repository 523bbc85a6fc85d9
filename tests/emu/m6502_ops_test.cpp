// Hand-checked unit tests of the 6502 core (emu/m6502.h): logic, compare and BIT, shifts,
// rotates and increments, flag instructions, branches and jumps, the stack and P's bits 4 and 5.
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

using testing::kB;
using testing::kC;
using testing::kD;
using testing::kI;
using testing::kN;
using testing::kU;
using testing::kV;
using testing::kZ;
using testing::M6502Test;

// ---------------------------------------------------------------- logic, compare, BIT

TEST_F(M6502Test, LogicOps) {
  poke(0x0040, {0x0F});
  st().a = 0xF0;
  program({0x05, 0x40,    // ORA $40 -> FF N
           0x29, 0x0F,    // AND #$0F -> 0F
           0x49, 0x0F,    // EOR #$0F -> 00 Z
           0x49, 0x80});  // EOR #$80 -> 80 N
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_EQ(st().a, 0xFF);
  EXPECT_TRUE(flag(kN));
  cpu.step();
  EXPECT_EQ(st().a, 0x0F);
  EXPECT_FALSE(flag(kN) || flag(kZ));
  cpu.step();
  EXPECT_EQ(st().a, 0x00);
  EXPECT_TRUE(flag(kZ));
  cpu.step();
  EXPECT_EQ(st().a, 0x80);
  EXPECT_TRUE(flag(kN));
  EXPECT_FALSE(flag(kZ));
}

TEST_F(M6502Test, CompareSetsCarryZeroNegative) {
  struct Case {
    std::uint8_t opcode, reg, m, flags;
  };
  const Case cases[] = {
      {0xC9, 0x40, 0x40, kZ | kC}, {0xC9, 0x40, 0x41, kN},      {0xC9, 0x40, 0xC0, kN},
      {0xC9, 0xC0, 0x40, kN | kC}, {0xC9, 0x41, 0x40, kC},      {0xE0, 0x10, 0x10, kZ | kC},
      {0xE0, 0x10, 0x11, kN},      {0xC0, 0xFF, 0x00, kN | kC}, {0xC0, 0x00, 0xFF, 0},
  };
  for (const Case& c : cases) {
    st().pc = 0x0200;
    st().p = kU | kV;  // V is untouched by compares
    st().a = st().x = st().y = 0x5A;
    (c.opcode == 0xC9 ? st().a : c.opcode == 0xE0 ? st().x : st().y) = c.reg;
    program({c.opcode, c.m});
    EXPECT_EQ(cpu.step(), 2);
    EXPECT_EQ(st().p, kU | kV | c.flags) << std::hex << int{c.opcode} << " " << int{c.reg} << " " << int{c.m};
  }
  // Memory forms: CMP abs,X with page crossing (5), CPX zp (3), CPY abs (4).
  poke(0x1300, {0x22});
  poke(0x0050, {0x33});
  poke(0x4000, {0x44});
  st().pc = 0x0200;
  st().a = 0x22;
  st().x = 0x33;
  st().y = 0x45;
  program({0xDD, 0xCD, 0x12,  // CMP $12CD,X (X=$33 -> $1300)
           0xE4, 0x50, 0xCC, 0x00, 0x40});
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_TRUE(flag(kZ) && flag(kC));
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_TRUE(flag(kZ) && flag(kC));
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_TRUE(!flag(kZ) && flag(kC));
}

TEST_F(M6502Test, BitCopiesBits7And6AndTestsAnd) {
  poke(0x0040, {0xC0});
  poke(0x1234, {0x41});
  st().a = 0x01;
  program({0x24, 0x40, 0x2C, 0x34, 0x12});
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_EQ(st().p, kU | kN | kV | kZ);
  EXPECT_EQ(cpu.step(), 4);
  EXPECT_EQ(st().p, kU | kV);
  EXPECT_EQ(st().a, 0x01);
}

// ---------------------------------------------------------------- shifts, rotates, inc/dec

TEST_F(M6502Test, ShiftsAndRotatesAccumulator) {
  program({0x0A, 0x4A, 0x2A, 0x6A, 0x6A});
  st().a = 0x81;
  EXPECT_EQ(cpu.step(), 2);  // ASL: 81 -> 02, C=1
  EXPECT_EQ(st().a, 0x02);
  EXPECT_EQ(st().p, kU | kC);
  EXPECT_EQ(cpu.step(), 2);  // LSR: 02 -> 01, C=0
  EXPECT_EQ(st().a, 0x01);
  EXPECT_EQ(st().p, kU);
  st().p = kU | kC;
  EXPECT_EQ(cpu.step(), 2);  // ROL: 01 C=1 -> 03, C=0
  EXPECT_EQ(st().a, 0x03);
  EXPECT_EQ(st().p, kU);
  EXPECT_EQ(cpu.step(), 2);  // ROR: 03 C=0 -> 01, C=1
  EXPECT_EQ(st().a, 0x01);
  EXPECT_EQ(st().p, kU | kC);
  EXPECT_EQ(cpu.step(), 2);  // ROR: 01 C=1 -> 80, C=1, N
  EXPECT_EQ(st().a, 0x80);
  EXPECT_EQ(st().p, kU | kC | kN);
}

TEST_F(M6502Test, ShiftsRotatesIncDecMemoryAllModes) {
  st().x = 0x10;
  poke(0x0040, {0x80});
  poke(0x0005, {0x01});  // $F5,X wraps
  poke(0x1234, {0x40});
  poke(0x1310, {0x01});  // $1300,X
  poke(0x0041, {0xFF});
  poke(0x2000, {0x00});
  poke(0x0051, {0x7F});
  poke(0x3010, {0x01});
  program({0x06, 0x40,          // ASL $40      5  80 -> 00 C Z
           0x56, 0xF5,          // LSR $F5,X    6  01 -> 00 C Z
           0x2E, 0x34, 0x12,    // ROL $1234    6  40 C=1 -> 81 N
           0x7E, 0x00, 0x13,    // ROR $1300,X  7  01 C=0 -> 00 C Z
           0xE6, 0x41,          // INC $41      5  FF -> 00 Z
           0xCE, 0x00, 0x20,    // DEC $2000    6  00 -> FF N
           0xF6, 0x41,          // INC $41,X    6  $51: 7F -> 80 N
           0xDE, 0x00, 0x30,    // DEC $3000,X  7  01 -> 00 Z
           0xFE, 0xF0, 0x30,    // INC $30F0,X  7  (crossing, still 7) $3100: 00 -> 01
           0x1E, 0xF0, 0x30});  // ASL $30F0,X  7  01 -> 02
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_EQ(bus.ram[0x0040], 0x00);
  EXPECT_EQ(st().p, kU | kC | kZ);
  EXPECT_EQ(cpu.step(), 6);
  EXPECT_EQ(bus.ram[0x0005], 0x00);
  EXPECT_EQ(st().p, kU | kC | kZ);
  EXPECT_EQ(cpu.step(), 6);
  EXPECT_EQ(bus.ram[0x1234], 0x81);
  EXPECT_EQ(st().p, kU | kN);
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(bus.ram[0x1310], 0x00);
  EXPECT_EQ(st().p, kU | kC | kZ);
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_EQ(bus.ram[0x0041], 0x00);
  EXPECT_EQ(st().p, kU | kC | kZ);  // INC leaves C alone
  EXPECT_EQ(cpu.step(), 6);
  EXPECT_EQ(bus.ram[0x2000], 0xFF);
  EXPECT_EQ(st().p, kU | kC | kN);
  EXPECT_EQ(cpu.step(), 6);
  EXPECT_EQ(bus.ram[0x0051], 0x80);
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(bus.ram[0x3010], 0x00);
  EXPECT_TRUE(flag(kZ));
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(bus.ram[0x3100], 0x01);
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(bus.ram[0x3100], 0x02);
  EXPECT_EQ(st().p & kC, 0);
}

TEST_F(M6502Test, RegisterIncDecAndTransfersWrap) {
  st().x = 0xFF;
  st().y = 0x00;
  program({0xE8, 0x88, 0xCA, 0xC8, 0x8A, 0xA8, 0xBA, 0x9A, 0xAA, 0x98});
  cpu.step();  // INX -> 00 Z
  EXPECT_EQ(st().x, 0x00);
  EXPECT_TRUE(flag(kZ));
  cpu.step();  // DEY -> FF N
  EXPECT_EQ(st().y, 0xFF);
  EXPECT_TRUE(flag(kN));
  cpu.step();  // DEX -> FF
  EXPECT_EQ(st().x, 0xFF);
  cpu.step();  // INY -> 00
  EXPECT_EQ(st().y, 0x00);
  EXPECT_TRUE(flag(kZ));
  cpu.step();  // TXA -> FF N
  EXPECT_EQ(st().a, 0xFF);
  EXPECT_TRUE(flag(kN));
  cpu.step();  // TAY
  EXPECT_EQ(st().y, 0xFF);
  cpu.step();  // TSX -> FD N
  EXPECT_EQ(st().x, 0xFD);
  st().x = 0x00;
  st().p = kU | kN;
  cpu.step();  // TXS: no flags
  EXPECT_EQ(st().s, 0x00);
  EXPECT_EQ(st().p, kU | kN);
  cpu.step();  // TAX
  EXPECT_EQ(st().x, 0xFF);
  st().y = 0x00;
  EXPECT_EQ(cpu.step(), 2);  // TYA -> 00 Z
  EXPECT_EQ(st().a, 0x00);
  EXPECT_TRUE(flag(kZ));
}

TEST_F(M6502Test, FlagInstructions) {
  program({0x38, 0xF8, 0x78, 0x18, 0xD8, 0x58, 0xB8, 0xEA});
  st().p = kU | kV;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(cpu.step(), 2);
  EXPECT_EQ(st().p, kU | kV | kC | kD | kI);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(cpu.step(), 2);
  EXPECT_EQ(st().p, kU);
  EXPECT_EQ(cpu.step(), 2);  // NOP
  EXPECT_EQ(st().pc, 0x0208);
}

// ---------------------------------------------------------------- branches, jumps

TEST_F(M6502Test, BranchesTakenNotTakenAndPageCross) {
  struct Case {
    std::uint8_t opcode, flag_set;  // the branch is taken when its flag is (not) set
    bool taken_when_set;
  };
  const Case cases[] = {{0x10, kN, false}, {0x30, kN, true}, {0x50, kV, false}, {0x70, kV, true},
                        {0x90, kC, false}, {0xB0, kC, true}, {0xD0, kZ, false}, {0xF0, kZ, true}};
  for (const Case& c : cases) {
    for (bool set : {false, true}) {
      const bool taken = set == c.taken_when_set;
      // Same page: $0200 +$10 -> $0212.
      st().pc = 0x0200;
      st().p = static_cast<std::uint8_t>(kU | (set ? c.flag_set : 0));
      program({c.opcode, 0x10});
      EXPECT_EQ(cpu.step(), taken ? 3 : 2) << std::hex << int{c.opcode} << " set=" << set;
      EXPECT_EQ(st().pc, taken ? 0x0212 : 0x0202);
      // Forward crossing: $02F0 +$10 -> $0302.
      st().pc = 0x02F0;
      poke(0x02F0, {c.opcode, 0x10});
      EXPECT_EQ(cpu.step(), taken ? 4 : 2);
      EXPECT_EQ(st().pc, taken ? 0x0302 : 0x02F2);
      // Backward crossing: $0300 -4 -> $02FE.
      st().pc = 0x0300;
      poke(0x0300, {c.opcode, 0xFC});
      EXPECT_EQ(cpu.step(), taken ? 4 : 2);
      EXPECT_EQ(st().pc, taken ? 0x02FE : 0x0302);
      // The page is judged from the next instruction's address: $02FD +1 -> $0300 crosses,
      // $02FE -2 -> $02FE does not.
      st().pc = 0x02FD;
      poke(0x02FD, {c.opcode, 0x01});
      EXPECT_EQ(cpu.step(), taken ? 4 : 2);
      st().pc = 0x02FC;
      poke(0x02FC, {c.opcode, 0xFE});
      EXPECT_EQ(cpu.step(), taken ? 3 : 2);
      EXPECT_EQ(st().pc, taken ? 0x02FC : 0x02FE);
    }
  }
}

TEST_F(M6502Test, JmpAbsoluteAndIndirectPageWrap) {
  program({0x4C, 0x00, 0x30});
  poke(0x3000, {0x6C, 0xFF, 0x02});  // JMP ($02FF): low from $02FF, high from $0200 (not $0300)
  poke(0x02FF, {0x34});
  poke(0x0300, {0x56});
  EXPECT_EQ(cpu.step(), 3);
  EXPECT_EQ(st().pc, 0x3000);
  // $0200 holds the first JMP's opcode $4C.
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_EQ(st().pc, 0x4C34);
  poke(0x4C34, {0x6C, 0x10, 0x00});  // no wrap: ($0010) -> $5678
  poke(0x0010, {0x78, 0x56});
  EXPECT_EQ(cpu.step(), 5);
  EXPECT_EQ(st().pc, 0x5678);
}

TEST_F(M6502Test, JsrRtsPushReturnAddressMinusOne) {
  program({0x20, 0x34, 0x12, 0xEA});
  poke(0x1234, {0x60});
  EXPECT_EQ(cpu.step(), 6);
  EXPECT_EQ(st().pc, 0x1234);
  EXPECT_EQ(st().s, 0xFB);
  EXPECT_EQ(bus.ram[0x01FD], 0x02);  // high byte first
  EXPECT_EQ(bus.ram[0x01FC], 0x02);  // $0202 = address of JSR's last byte
  EXPECT_EQ(cpu.step(), 6);
  EXPECT_EQ(st().pc, 0x0203);
  EXPECT_EQ(st().s, 0xFD);
}

// ---------------------------------------------------------------- stack, P bits 4/5

TEST_F(M6502Test, PhpSetsBreakAndUnusedBitsPlpIgnoresThem) {
  st().p = kU | kC | kN;
  program({0x08, 0x28, 0x28, 0x48, 0x68, 0x68});
  EXPECT_EQ(cpu.step(), 3);  // PHP
  EXPECT_EQ(bus.ram[0x01FD], kU | kB | kC | kN);
  bus.ram[0x01FD] = 0x00;
  EXPECT_EQ(cpu.step(), 4);  // PLP $00: bit 5 still reads 1, bit 4 is not a flag
  EXPECT_EQ(st().p, kU);
  bus.ram[0x01FD] = 0xFF;
  st().s = 0xFC;
  EXPECT_EQ(cpu.step(), 4);  // PLP $FF
  EXPECT_EQ(st().p, 0xFF & ~kB);
  st().a = 0x00;
  st().p = kU;
  EXPECT_EQ(cpu.step(), 3);  // PHA: no flags
  EXPECT_EQ(st().p, kU);
  EXPECT_EQ(bus.ram[0x01FD], 0x00);
  bus.ram[0x01FD] = 0x80;
  EXPECT_EQ(cpu.step(), 4);  // PLA sets N/Z
  EXPECT_EQ(st().a, 0x80);
  EXPECT_EQ(st().p, kU | kN);
}

TEST_F(M6502Test, StackWrapsWithinPageOne) {
  st().s = 0x00;
  st().a = 0x42;
  program({0x48, 0x68, 0x68});
  cpu.step();  // PHA at $0100, S -> $FF
  EXPECT_EQ(bus.ram[0x0100], 0x42);
  EXPECT_EQ(st().s, 0xFF);
  cpu.step();  // PLA from $0100, S -> $00
  EXPECT_EQ(st().a, 0x42);
  EXPECT_EQ(st().s, 0x00);
  bus.ram[0x0101] = 0x17;
  cpu.step();  // PLA from $0101
  EXPECT_EQ(st().a, 0x17);
  EXPECT_EQ(st().s, 0x01);
  // JSR with S = $00 pushes to $0100 and $01FF.
  st().s = 0x00;
  st().pc = 0x0300;
  poke(0x0300, {0x20, 0x00, 0x04});
  cpu.step();
  EXPECT_EQ(bus.ram[0x0100], 0x03);
  EXPECT_EQ(bus.ram[0x01FF], 0x02);
  EXPECT_EQ(st().s, 0xFE);
}

}  // namespace
}  // namespace xacktr::emu
