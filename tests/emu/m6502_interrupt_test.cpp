// Hand-checked unit tests of the 6502 core (emu/m6502.h): BRK, IRQ and NMI, jams, the cycle
// table of every opcode, run_until's boundaries, and the Bus contract (access order, callbacks).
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
using testing::kU;
using testing::M6502Test;

// ---------------------------------------------------------------- BRK, IRQ, NMI

TEST_F(M6502Test, BrkPushesPcPlusTwoAndBreakFlagRtiRestores) {
  vector(0xFFFE, 0x4000);
  st().p = kU | kD | kC;
  program({0x00, 0xFF, 0xEA});
  poke(0x4000, {0x40});
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(st().pc, 0x4000);
  EXPECT_EQ(st().s, 0xFA);
  EXPECT_EQ(bus.ram[0x01FD], 0x02);
  EXPECT_EQ(bus.ram[0x01FC], 0x02);               // BRK skips its padding byte
  EXPECT_EQ(bus.ram[0x01FB], kU | kB | kD | kC);  // B set in the pushed copy
  EXPECT_EQ(st().p, kU | kD | kC | kI);           // D not cleared on NMOS
  EXPECT_EQ(cpu.step(), 6);                       // RTI
  EXPECT_EQ(st().pc, 0x0202);
  EXPECT_EQ(st().p, kU | kD | kC);  // B not a flag, I restored
  EXPECT_EQ(st().s, 0xFD);
}

TEST_F(M6502Test, IrqMaskedByIAndServicedWhenClear) {
  vector(0xFFFE, 0x4000);
  poke(0x4000, {0x40});  // RTI
  program({0xEA, 0xEA, 0xEA, 0xEA});
  st().p = kU | kI;
  cpu.set_irq(true);
  EXPECT_EQ(cpu.step(), 2);  // masked: the NOP runs
  EXPECT_EQ(st().pc, 0x0201);
  st().p = kU | kC;
  EXPECT_EQ(cpu.step(), 7);  // unmasked: interrupt sequence
  EXPECT_EQ(st().pc, 0x4000);
  EXPECT_EQ(bus.ram[0x01FD], 0x02);
  EXPECT_EQ(bus.ram[0x01FC], 0x01);     // the address of the instruction not yet run
  EXPECT_EQ(bus.ram[0x01FB], kU | kC);  // B clear for a hardware interrupt
  EXPECT_EQ(st().p, kU | kC | kI);
  EXPECT_EQ(cpu.step(), 6);  // RTI: I = 0 at once
  EXPECT_EQ(st().pc, 0x0201);
  EXPECT_EQ(cpu.step(), 7);  // the line is still asserted: taken again
  EXPECT_EQ(st().pc, 0x4000);
  cpu.step();  // RTI
  cpu.set_irq(false);
  EXPECT_EQ(cpu.step(), 2);
  EXPECT_EQ(st().pc, 0x0202);
}

TEST_F(M6502Test, CliAndPlpDelayIrqByOneInstructionSeiLetsOneThrough) {
  vector(0xFFFE, 0x4000);
  poke(0x4000, {0xEA, 0xEA, 0xEA});
  program({0x58, 0xEA, 0xEA});  // CLI, NOP, NOP
  st().p = kU | kI;
  cpu.set_irq(true);
  EXPECT_EQ(cpu.step(), 2);  // CLI
  EXPECT_EQ(cpu.step(), 2);  // the NOP after CLI still runs
  EXPECT_EQ(st().pc, 0x0202);
  EXPECT_EQ(cpu.step(), 7);  // then the IRQ
  EXPECT_EQ(st().pc, 0x4000);

  // PLP clearing I: same one-instruction delay.
  st().pc = 0x0300;
  st().s = 0xFC;
  bus.ram[0x01FD] = kU;
  poke(0x0300, {0x28, 0xEA, 0xEA});
  EXPECT_EQ(cpu.step(), 4);  // PLP
  EXPECT_EQ(cpu.step(), 2);  // NOP
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(st().pc, 0x4000);

  // SEI with the line rising during it: the poll still saw I = 0, so the IRQ is taken, with I
  // set in the pushed P.
  cpu.set_irq(false);
  st().pc = 0x0310;
  st().p = kU;
  poke(0x0310, {0x78, 0xEA});
  EXPECT_EQ(cpu.step(), 2);  // SEI
  cpu.set_irq(true);
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(bus.ram[0x0100 + st().s + 1], kU | kI);
  EXPECT_EQ(cpu.step(), 2);  // handler's NOP; I is set now, so no further IRQ
  EXPECT_EQ(cpu.step(), 2);
  EXPECT_EQ(st().pc, 0x4002);
}

TEST_F(M6502Test, NmiIsEdgeTriggeredIgnoresIAndWinsOverIrq) {
  vector(0xFFFA, 0x5000);
  vector(0xFFFE, 0x4000);
  poke(0x5000, {0x40});  // RTI
  poke(0x4000, {0x40});
  program({0xEA, 0xEA, 0xEA});
  st().p = kU | kI;
  cpu.trigger_nmi();
  EXPECT_TRUE(st().nmi_pending);
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_FALSE(st().nmi_pending);
  EXPECT_EQ(st().pc, 0x5000);
  EXPECT_EQ(bus.ram[0x01FB], kU | kI);
  EXPECT_EQ(cpu.step(), 6);  // RTI
  EXPECT_EQ(cpu.step(), 2);  // edge already consumed: no second NMI
  EXPECT_EQ(st().pc, 0x0201);
  // Both pending: NMI first.
  st().p = kU;
  cpu.set_irq(true);
  cpu.trigger_nmi();
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(st().pc, 0x5000);
  // The first handler instruction always runs before the next interrupt (I is set anyway).
  EXPECT_EQ(cpu.step(), 6);  // RTI restores I = 0
  EXPECT_EQ(cpu.step(), 7);  // now the IRQ
  EXPECT_EQ(st().pc, 0x4000);
  cpu.set_irq(false);
  // An NMI arriving right after an IRQ sequence waits for one handler instruction.
  cpu.trigger_nmi();
  EXPECT_EQ(cpu.step(), 6);  // RTI at $4000 runs first
  EXPECT_EQ(cpu.step(), 7);
  EXPECT_EQ(st().pc, 0x5000);
}

// ---------------------------------------------------------------- jam, cycle table, run_until

// Independent table of the documented opcodes' base cycle counts (0 = undocumented).
constexpr int kBaseCycles[256] = {
    7, 6, 0, 0, 0, 3, 5, 0, 3, 2, 2, 0, 0, 4, 6, 0,  // 0x
    2, 5, 0, 0, 0, 4, 6, 0, 2, 4, 0, 0, 0, 4, 7, 0,  // 1x
    6, 6, 0, 0, 3, 3, 5, 0, 4, 2, 2, 0, 4, 4, 6, 0,  // 2x
    2, 5, 0, 0, 0, 4, 6, 0, 2, 4, 0, 0, 0, 4, 7, 0,  // 3x
    6, 6, 0, 0, 0, 3, 5, 0, 3, 2, 2, 0, 3, 4, 6, 0,  // 4x
    2, 5, 0, 0, 0, 4, 6, 0, 2, 4, 0, 0, 0, 4, 7, 0,  // 5x
    6, 6, 0, 0, 0, 3, 5, 0, 4, 2, 2, 0, 5, 4, 6, 0,  // 6x
    2, 5, 0, 0, 0, 4, 6, 0, 2, 4, 0, 0, 0, 4, 7, 0,  // 7x
    0, 6, 0, 0, 3, 3, 3, 0, 2, 0, 2, 0, 4, 4, 4, 0,  // 8x
    2, 6, 0, 0, 4, 4, 4, 0, 2, 5, 2, 0, 0, 5, 0, 0,  // 9x
    2, 6, 2, 0, 3, 3, 3, 0, 2, 2, 2, 0, 4, 4, 4, 0,  // Ax
    2, 5, 0, 0, 4, 4, 4, 0, 2, 4, 2, 0, 4, 4, 4, 0,  // Bx
    2, 6, 0, 0, 3, 3, 5, 0, 2, 2, 2, 0, 4, 4, 6, 0,  // Cx
    2, 5, 0, 0, 0, 4, 6, 0, 2, 4, 0, 0, 0, 4, 7, 0,  // Dx
    2, 6, 0, 0, 3, 3, 5, 0, 2, 2, 2, 0, 4, 4, 6, 0,  // Ex
    2, 5, 0, 0, 0, 4, 6, 0, 2, 4, 0, 0, 0, 4, 7, 0,  // Fx
};

TEST_F(M6502Test, EveryDocumentedOpcodeHasItsCycleCountAndUndocumentedOnesJam) {
  int documented = 0;
  auto fresh_bus = std::make_unique<FlatMemoryBus>();
  for (int op = 0; op < 256; ++op) {
    fresh_bus->ram.fill(0);
    M6502<FlatMemoryBus> c(*fresh_bus);
    // Operands $00 $00 and X = Y = 0: no page crossing anywhere. P = $20: N V Z C clear, so
    // BPL BVC BCC BNE are taken (offset 0, same page: 3 cycles) and the others are not.
    fresh_bus->ram[0x0200] = static_cast<std::uint8_t>(op);
    c.state().pc = 0x0200;
    c.state().s = 0xFD;
    c.state().p = kU;
    const int cycles = c.step();
    int expected = kBaseCycles[op];
    if (op == 0x10 || op == 0x50 || op == 0x90 || op == 0xD0) ++expected;
    EXPECT_EQ(cycles, expected) << "opcode $" << std::hex << op;
    EXPECT_EQ(c.state().jammed, kBaseCycles[op] == 0) << "opcode $" << std::hex << op;
    EXPECT_EQ(c.state().cycles, static_cast<std::uint64_t>(expected));
    if (kBaseCycles[op] == 0) {
      EXPECT_EQ(c.state().pc, 0x0200) << "PC stays on the jamming opcode";
    } else {
      ++documented;
    }
  }
  EXPECT_EQ(documented, 151);
}

TEST_F(M6502Test, JamStopsUntilReset) {
  vector(0xFFFC, 0x0300);
  program({0xEA, 0x02, 0xEA});
  poke(0x0300, {0xEA});
  EXPECT_EQ(cpu.step(), 2);
  EXPECT_EQ(cpu.step(), 0);
  EXPECT_TRUE(st().jammed);
  EXPECT_EQ(st().pc, 0x0201);
  EXPECT_EQ(st().cycles, 2U);
  EXPECT_EQ(cpu.step(), 0);
  cpu.trigger_nmi();
  EXPECT_EQ(cpu.run_until(1000), 2U);  // returns at once, even with an NMI pending
  EXPECT_EQ(st().pc, 0x0201);
  cpu.reset();
  EXPECT_FALSE(st().jammed);
  EXPECT_EQ(st().pc, 0x0300);
  EXPECT_EQ(cpu.step(), 2);
}

TEST_F(M6502Test, RunUntilStopsAtFirstInstructionBoundaryAtOrPastTarget) {
  // An endless loop: LDA $1234,X (4) / JMP $0200 (3).
  program({0xBD, 0x34, 0x12, 0x4C, 0x00, 0x02});
  EXPECT_EQ(cpu.run_until(4), 4U);
  EXPECT_EQ(cpu.run_until(5), 7U);      // overshoots to the end of the JMP
  EXPECT_EQ(cpu.run_until(7), 7U);      // already there: nothing runs
  EXPECT_EQ(cpu.run_until(700), 700U);  // 100 iterations of 7 cycles
  EXPECT_EQ(st().pc, 0x0200);
}

// A bus that records accesses and can poke the CPU from its callbacks.
struct RecordingBus {
  struct Access {
    bool write;
    std::uint16_t addr;
    std::uint8_t value;
    std::uint64_t cycles_at_access;
    std::uint16_t pc_at_access;
  };
  std::array<std::uint8_t, 65536> ram{};
  std::vector<Access> log;
  M6502<RecordingBus>* cpu = nullptr;
  std::uint16_t stop_on_write_to = 0;  // 0 = never
  std::uint16_t irq_on_write_to = 0;   // 0 = never

  std::uint8_t read(std::uint16_t a) {
    log.push_back({false, a, ram[a], cpu->state().cycles, cpu->state().pc});
    return ram[a];
  }
  void write(std::uint16_t a, std::uint8_t v) {
    log.push_back({true, a, v, cpu->state().cycles, cpu->state().pc});
    ram[a] = v;
    if (a == stop_on_write_to) cpu->request_stop();
    if (a == irq_on_write_to) cpu->set_irq(true);
  }
};

class M6502BusTest : public ::testing::Test {
 protected:
  M6502BusTest() {
    bus.cpu = &cpu;
    cpu.state().pc = 0x0200;
    cpu.state().s = 0xFD;
    cpu.state().p = kU;
  }
  void program(std::initializer_list<std::uint8_t> bytes) {
    std::uint16_t a = 0x0200;
    for (std::uint8_t b : bytes) bus.ram[a++] = b;
  }
  using A = RecordingBus::Access;
  static void expect_log(const std::vector<A>& got, std::initializer_list<std::pair<bool, std::uint16_t>> want) {
    ASSERT_EQ(got.size(), want.size());
    std::size_t i = 0;
    for (const auto& [write, addr] : want) {
      EXPECT_EQ(got[i].write, write) << "access " << i;
      EXPECT_EQ(got[i].addr, addr) << "access " << i;
      ++i;
    }
  }
  RecordingBus bus;
  M6502<RecordingBus> cpu{bus};
};

TEST_F(M6502BusTest, AccessPatternsOfStoresRmwAndJsr) {
  cpu.state().x = 0x10;
  program({0x9D, 0xF8, 0x12,    // STA $12F8,X: no read of the target, one write
           0xEE, 0x00, 0x30,    // INC $3000: one read, one write (no NMOS double write)
           0x20, 0x00, 0x40});  // JSR $4000: low byte, two pushes, high byte
  cpu.step();
  expect_log(bus.log, {{false, 0x0200}, {false, 0x0201}, {false, 0x0202}, {true, 0x1308}});
  bus.log.clear();
  cpu.step();
  expect_log(bus.log, {{false, 0x0203}, {false, 0x0204}, {false, 0x0205}, {false, 0x3000}, {true, 0x3000}});
  bus.log.clear();
  cpu.step();
  expect_log(bus.log, {{false, 0x0206}, {false, 0x0207}, {true, 0x01FD}, {true, 0x01FC}, {false, 0x0208}});
}

TEST_F(M6502BusTest, CallbacksSeeInstructionStartCyclesAndPc) {
  program({0xEA, 0x8D, 0x00, 0x30, 0xEA});
  cpu.run_until(8);
  ASSERT_EQ(bus.log.size(), 6U);
  EXPECT_EQ(bus.log[1].cycles_at_access, 2U);  // STA's opcode fetch
  EXPECT_EQ(bus.log[4].write, true);           // STA's write, on its 4th cycle, reports the start
  EXPECT_EQ(bus.log[4].cycles_at_access, 2U);
  EXPECT_EQ(bus.log[4].pc_at_access, 0x0201);
  EXPECT_EQ(bus.log[5].cycles_at_access, 6U);  // the next NOP
  EXPECT_EQ(bus.log[5].pc_at_access, 0x0204);
}

TEST_F(M6502BusTest, RequestStopFromCallbackEndsRunAfterCurrentInstruction) {
  program({0xEA, 0x8D, 0x00, 0x30, 0x4C, 0x04, 0x02});  // NOP, STA $3000, JMP * (3 cycles)
  bus.stop_on_write_to = 0x3000;
  EXPECT_EQ(cpu.run_until(1000), 6U);
  EXPECT_EQ(cpu.state().pc, 0x0204);
  EXPECT_EQ(cpu.run_until(1000), 1002U);  // the request does not linger: 6 + 332 * 3
}

TEST_F(M6502BusTest, IrqRaisedFromCallbackIsTakenAtNextBoundary) {
  // STA $3000 raises the line from inside the write; the IRQ is serviced right after the store,
  // within the same run_until.
  program({0x8D, 0x00, 0x30, 0xEA});
  bus.ram[0xFFFE] = 0x00;
  bus.ram[0xFFFF] = 0x40;
  bus.ram[0x4000] = 0xEA;
  bus.irq_on_write_to = 0x3000;
  EXPECT_EQ(cpu.run_until(5), 11U);  // 4 (STA) + 7 (IRQ sequence)
  EXPECT_EQ(cpu.state().pc, 0x4000);
  EXPECT_TRUE(cpu.state().irq_line);
}

}  // namespace
}  // namespace xacktr::emu
