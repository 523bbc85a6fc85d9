// m6502.h: an instruction-stepped MOS 6502 (NMOS) CPU core with exact cycle accounting.
//
// ## Usage
//
//   struct MyBus {                                  // any type with these two members
//     std::uint8_t read(std::uint16_t addr);
//     void write(std::uint16_t addr, std::uint8_t value);
//   };
//   MyBus bus;
//   xacktr::emu::M6502<MyBus> cpu(bus);
//   cpu.reset();                                    // PC from $FFFC/$FFFD, 7 cycles
//   std::uint64_t frame_end = 0;
//   while (running) {
//     frame_end += kCyclesPerFrame;                 // absolute targets: overshoot does not drift
//     cpu.set_irq(device_wants_irq());              // level; or cpu.trigger_nmi() for an edge
//     cpu.run_until(frame_end);                     // may overshoot by up to 6 cycles
//     if (cpu.state().jammed) break;                // an undocumented opcode stopped the CPU
//   }
//
// ## The Bus contract
//
// - read(addr) and write(addr, value) are called once per data access the instruction really
//   makes, in the chip's order: opcode and operand fetches, pointer reads of indirect modes, the
//   operand read, the result write, stack pushes and pulls, vector reads.
// - Dummy accesses are NOT made: no extra read on page crossing or of the byte after a one-byte
//   instruction, no dummy stack read, and read-modify-write instructions (ASL INC ...) write the
//   result once (the NMOS chip first writes the unmodified value back). Write-sensitive I/O that
//   relies on that double write is not supported.
// - During a callback, state().cycles and state().pc hold the values at the start of the current
//   instruction (or interrupt sequence); the other registers in state() are stale until the
//   step()/run_until() call returns. A callback may call set_irq(), trigger_nmi() and
//   request_stop(); it must not call step(), run_until() or reset().
// - Bus methods should be inline-visible (defined in a header): the core is a template so that
//   the compiler can inline them into the dispatch loop.
//
// ## What is emulated
//
// - All 151 documented opcodes and 13 addressing modes, with the NMOS flag behaviour: decimal
//   ADC/SBC give the NMOS N, V and Z (Z from the binary result; N and V from the intermediate
//   result of ADC, all of SBC's flags from the binary subtraction); D is not cleared by
//   interrupts or reset.
// - Cycle counts per instruction, including +1 for page crossing on indexed/indirect-indexed
//   reads (stores and read-modify-write are fixed: STA abs,X is always 5) and +1/+2 for taken
//   branches without/with a page crossing. Reset and interrupt sequences take 7 cycles.
// - JMP ($xxFF) reads the high byte from $xx00; zero-page indexing and pointers wrap in page 0;
//   the stack wraps in page 1.
// - IRQ (level, masked by I), NMI (edge latched by trigger_nmi, serviced first), BRK (pushes P
//   with B set), RTI. Interrupt latency as on the chip: CLI, SEI and PLP change I after the
//   interrupt poll, so the instruction after a CLI still runs before a pending IRQ (and an IRQ
//   pending at SEI is still taken); RTI changes I at once; the first instruction of a handler
//   always runs before the next interrupt is taken.
// - Undocumented opcodes (105 of them) jam the CPU: state().jammed becomes true, PC stays on the
//   offending opcode, no cycles are used; step() returns 0 and run_until() returns at once until
//   reset() is called.
//
// ## What is not emulated
//
// - Undocumented opcodes' effects (LAX, SAX, ...), dummy accesses (see above), the RDY line,
//   NMI hijacking of a BRK/IRQ sequence, the exact cycle within an instruction at which an access
//   happens (the bus sees only the instruction's start cycle), CMOS (65C02) behaviour.
//
// ## State
//
// M6502State is the complete CPU state: copying it out and back restores the CPU exactly. It has
// no padding bytes (explicit `reserved` bytes, kept zero), so serializing it verbatim is
// deterministic.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "xacktr/emu/m6502_exec.h"

namespace xacktr::emu {

struct M6502State {
  std::uint16_t pc = 0;
  std::uint8_t a = 0;
  std::uint8_t x = 0;
  std::uint8_t y = 0;
  std::uint8_t s = 0;
  std::uint8_t p = 0x24;     // NV-BDIZC; bit 5 always reads as 1, bit 4 (B) is stored as 0
  bool irq_line = false;     // level-triggered IRQ input (set by the bus owner)
  bool nmi_pending = false;  // edge latched by trigger_nmi(), cleared when serviced or by reset()
  bool jammed = false;       // executed an undocumented opcode; stays stopped until reset()
  // Interrupt-poll mode for the next instruction boundary (one of the kPoll* values): models the
  // one-instruction delay of CLI/SEI/PLP and the no-poll after an interrupt sequence.
  std::uint8_t int_poll = 0;
  std::uint8_t reserved[5] = {};  // explicit padding, always zero
  std::uint64_t cycles = 0;       // total CPU cycles executed since power-on

  static constexpr std::uint8_t kPollNormal = m6502_detail::kPollNormal;  // IRQ masked by P.I
  // IRQ masked (I was 1 before CLI/PLP)
  static constexpr std::uint8_t kPollIrqMasked = m6502_detail::kPollIrqMasked;
  // IRQ not masked (I was 0 before SEI/PLP)
  static constexpr std::uint8_t kPollIrqUnmasked = m6502_detail::kPollIrqUnmasked;
  static constexpr std::uint8_t kPollNone = m6502_detail::kPollNone;  // after an interrupt sequence: no poll
};
static_assert(std::is_trivially_copyable_v<M6502State>);
static_assert(sizeof(M6502State) == 24 && offsetof(M6502State, cycles) == 16, "no padding bytes");

// The trivial 64 KiB RAM bus used by tests, the Dormann test and the benchmark.
struct FlatMemoryBus {
  std::array<std::uint8_t, 65536> ram{};
  std::uint8_t read(std::uint16_t a) noexcept { return ram[a]; }
  void write(std::uint16_t a, std::uint8_t v) noexcept { ram[a] = v; }
};

// Threading: single-threaded, like the Bus it drives.
template <typename Bus>
class M6502 {
 public:
  // Power-on state: registers 0, S = 0, P = $24; call reset() (or set state()) before running.
  explicit M6502(Bus& bus) noexcept : bus_(bus) {}

  // Reset sequence: S -= 3 (no writes), I = 1, PC from $FFFC/$FFFD, +7 cycles; clears jammed,
  // a latched NMI and a pending request_stop(). A, X, Y, D and the IRQ line are kept.
  void reset() noexcept {
    st_.s = static_cast<std::uint8_t>(st_.s - 3);
    st_.p = static_cast<std::uint8_t>((st_.p | 0x24) & ~0x10);
    st_.pc = static_cast<std::uint16_t>(bus_.read(0xFFFC) | (bus_.read(0xFFFD) << 8));
    st_.cycles += 7;
    st_.jammed = false;
    st_.nmi_pending = false;
    st_.int_poll = M6502State::kPollNormal;
    stop_requested_ = false;
  }

  // Runs one instruction or services one pending NMI/IRQ; returns the cycles used (0 if jammed).
  int step() noexcept {
    const std::uint64_t before = st_.cycles;
    return static_cast<int>(run_until(before + 1) - before);
  }

  // Steps while state().cycles < cycle_target, the CPU is not jammed and no request_stop() came;
  // returns state().cycles (which may exceed the target by up to 6 cycles).
  std::uint64_t run_until(std::uint64_t cycle_target) noexcept;

  void set_irq(bool level) noexcept { st_.irq_line = level; }
  void trigger_nmi() noexcept { st_.nmi_pending = true; }
  // Makes the running run_until()/step() return after the current instruction (for bus
  // callbacks, e.g. a "wait for end of line" register). Outside a run it has no effect.
  void request_stop() noexcept { stop_requested_ = true; }

  M6502State& state() noexcept { return st_; }
  const M6502State& state() const noexcept { return st_; }

 private:
  bool take_interrupt(m6502_detail::Exec<Bus>& e) noexcept;

  Bus& bus_;
  M6502State st_{};
  bool stop_requested_ = false;
};

template <typename Bus>
std::uint64_t M6502<Bus>::run_until(std::uint64_t cycle_target) noexcept {
  if (st_.jammed) {
    stop_requested_ = false;
    return st_.cycles;
  }
  m6502_detail::Exec<Bus> e{.bus = bus_,
                            .cyc = st_.cycles,
                            .pc = st_.pc,
                            .a = st_.a,
                            .x = st_.x,
                            .y = st_.y,
                            .s = st_.s,
                            .poll = st_.int_poll};
  e.unpack_p(st_.p);
  while (e.cyc < cycle_target) {
    st_.cycles = e.cyc;  // what bus callbacks see: the instruction's start
    st_.pc = e.pc;
    if (st_.nmi_pending | st_.irq_line | stop_requested_) [[unlikely]] {
      if (stop_requested_) break;
      if (take_interrupt(e)) continue;
    } else {
      e.poll = M6502State::kPollNormal;
    }
    if (!e.execute(e.fetch())) [[unlikely]] {
      st_.jammed = true;
      break;
    }
  }
  st_.pc = e.pc;
  st_.a = e.a;
  st_.x = e.x;
  st_.y = e.y;
  st_.s = e.s;
  st_.p = e.pack_p();
  st_.int_poll = e.poll;
  st_.cycles = e.cyc;
  stop_requested_ = false;
  return e.cyc;
}

// The interrupt poll at an instruction boundary: a latched NMI first, then a level IRQ unless I
// masks it (or masked it before a CLI / PLP: the one-instruction delay). True when one was taken.
template <typename Bus>
[[gnu::always_inline]] inline bool M6502<Bus>::take_interrupt(m6502_detail::Exec<Bus>& e) noexcept {
  const std::uint8_t mode = e.poll;
  e.poll = M6502State::kPollNormal;
  if (mode == M6502State::kPollNone) return false;
  const bool irq_masked = mode == M6502State::kPollIrqMasked || (mode == M6502State::kPollNormal && e.fi != 0);
  const bool nmi = st_.nmi_pending;
  if (!nmi && !(st_.irq_line && !irq_masked)) return false;
  if (nmi) st_.nmi_pending = false;
  e.interrupt(nmi ? 0xFFFA : 0xFFFE, 0);
  return true;
}

}  // namespace xacktr::emu
