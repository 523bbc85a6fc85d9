// The 6502's instruction set for m6502.h: the registers of one run_until() call and the
// addressing modes, operations and instruction shapes as small inline functions, with the
// decoder as one switch of one line per documented opcode. Private to m6502.h (include that).
//
// Speed: M6502::run_until keeps an Exec on its stack and every member here is forced inline, so
// the compiler keeps the registers in machine registers (the Exec's address never escapes: the
// bus sees only addresses and values) and the switch compiles to one jump table.
#pragma once

#include <cstdint>

namespace xacktr::emu::m6502_detail {

#define XACKTR_M6502_INLINE [[gnu::always_inline]] inline

struct DecimalResult {
  std::uint8_t a, n, z, c, v;  // n: bit 7 is N; z: 0 means Z set; c, v: 0 or 1
};

// NMOS decimal ADC (after Bruce Clark, "Decimal Mode", appendix A): the accumulator and C from
// the BCD-adjusted sum, N and V from the sum before the high-digit adjustment, Z from the binary
// sum.
constexpr DecimalResult adc_decimal(std::uint8_t a, std::uint8_t m, std::uint8_t c) noexcept {
  int lo = (a & 0x0F) + (m & 0x0F) + c;
  if (lo >= 0x0A) lo = ((lo + 0x06) & 0x0F) + 0x10;
  const int sum_signed = static_cast<std::int8_t>(a & 0xF0) + static_cast<std::int8_t>(m & 0xF0) + lo;
  int sum = (a & 0xF0) + (m & 0xF0) + lo;
  const auto n = static_cast<std::uint8_t>(sum & 0x80);
  const auto v = static_cast<std::uint8_t>(sum_signed < -128 || sum_signed > 127);
  if (sum >= 0xA0) sum += 0x60;
  return {static_cast<std::uint8_t>(sum), n, static_cast<std::uint8_t>(a + m + c),
          static_cast<std::uint8_t>(sum >= 0x100), v};
}

// NMOS decimal SBC: all flags from the binary subtraction, the accumulator BCD-adjusted.
constexpr DecimalResult sbc_decimal(std::uint8_t a, std::uint8_t m, std::uint8_t c) noexcept {
  const unsigned bin = static_cast<unsigned>(a) + static_cast<std::uint8_t>(~m) + c;
  const auto bin8 = static_cast<std::uint8_t>(bin);
  const auto v = static_cast<std::uint8_t>(((a ^ m) & (a ^ bin8) & 0x80) != 0);
  int lo = (a & 0x0F) - (m & 0x0F) + c - 1;
  if (lo < 0) lo = ((lo - 0x06) & 0x0F) - 0x10;
  int res = (a & 0xF0) - (m & 0xF0) + lo;
  if (res < 0) res -= 0x60;
  return {static_cast<std::uint8_t>(res), bin8, bin8, static_cast<std::uint8_t>(bin >> 8), v};
}

// Interrupt-poll modes at the next instruction boundary (M6502State::int_poll, which names them).
inline constexpr std::uint8_t kPollNormal = 0;
inline constexpr std::uint8_t kPollIrqMasked = 1;
inline constexpr std::uint8_t kPollIrqUnmasked = 2;
inline constexpr std::uint8_t kPollNone = 3;

template <typename Bus>
struct Exec {
  Bus& bus;
  std::uint64_t cyc = 0;
  std::uint16_t pc = 0;
  std::uint8_t a = 0, x = 0, y = 0, s = 0;
  // The flags kept apart: N is bit 7 of fn, Z is set iff fz == 0, the others are 0 or 1.
  std::uint8_t fn = 0, fz = 1, fc = 0, fv = 0, fd = 0, fi = 0;
  std::uint8_t poll = kPollNormal;  // the interrupt poll before the next instruction

  // Bus accesses and the stack (page 1, wrapping).
  XACKTR_M6502_INLINE std::uint8_t rd(unsigned addr) { return bus.read(static_cast<std::uint16_t>(addr)); }
  XACKTR_M6502_INLINE void wr(unsigned addr, unsigned v) {
    bus.write(static_cast<std::uint16_t>(addr), static_cast<std::uint8_t>(v));
  }
  XACKTR_M6502_INLINE std::uint8_t fetch() { return rd(pc++); }
  XACKTR_M6502_INLINE std::uint16_t word(unsigned lo_addr, unsigned hi_addr) {
    const std::uint8_t lo = rd(lo_addr);
    return static_cast<std::uint16_t>(lo | (rd(hi_addr) << 8));
  }
  XACKTR_M6502_INLINE void push(unsigned v) { wr(0x100U | s--, v); }
  XACKTR_M6502_INLINE std::uint8_t pull() { return rd(0x100U | ++s); }

  // Flags.
  XACKTR_M6502_INLINE void nz(std::uint8_t v) { fn = fz = v; }
  XACKTR_M6502_INLINE std::uint8_t pack_p() const {
    return static_cast<std::uint8_t>((fn & 0x80) | (fv << 6) | 0x20 | (fd << 3) | (fi << 2) | ((fz == 0) << 1) | fc);
  }
  XACKTR_M6502_INLINE void unpack_p(std::uint8_t p) {
    fn = p;
    fz = (p & 0x02) != 0 ? 0 : 1;
    fc = p & 1;
    fv = (p >> 6) & 1;
    fd = (p >> 3) & 1;
    fi = (p >> 2) & 1;
  }

  // Addressing modes: the effective address, operand bytes fetched. The _r forms (indexed reads)
  // add the page-crossing cycle; the _w forms (stores, read-modify-write) do not.
  XACKTR_M6502_INLINE std::uint16_t zp() { return fetch(); }
  XACKTR_M6502_INLINE std::uint16_t zpx() { return static_cast<std::uint8_t>(fetch() + x); }
  XACKTR_M6502_INLINE std::uint16_t zpy() { return static_cast<std::uint8_t>(fetch() + y); }
  XACKTR_M6502_INLINE std::uint16_t abs() {
    const std::uint16_t ea = word(pc, pc + 1U);
    pc = static_cast<std::uint16_t>(pc + 2);
    return ea;
  }
  XACKTR_M6502_INLINE std::uint16_t abs_w(std::uint8_t index) { return static_cast<std::uint16_t>(abs() + index); }
  XACKTR_M6502_INLINE std::uint16_t abs_r(std::uint8_t index) { return crossing(abs(), index); }
  XACKTR_M6502_INLINE std::uint16_t izx() {  // ($zp,X): the pointer wraps in page 0
    const std::uint8_t p = static_cast<std::uint8_t>(fetch() + x);
    return word(p, static_cast<std::uint8_t>(p + 1));
  }
  XACKTR_M6502_INLINE std::uint16_t izy_w() { return static_cast<std::uint16_t>(pointer() + y); }
  XACKTR_M6502_INLINE std::uint16_t izy_r() { return crossing(pointer(), y); }
  XACKTR_M6502_INLINE std::uint16_t pointer() {  // ($zp) of ($zp),Y
    const std::uint8_t p = fetch();
    return word(p, static_cast<std::uint8_t>(p + 1));
  }
  XACKTR_M6502_INLINE std::uint16_t crossing(std::uint16_t base, std::uint8_t index) {
    const auto ea = static_cast<std::uint16_t>(base + index);
    cyc += ((base ^ ea) >> 8) & 1;
    return ea;
  }

  // Operations on an operand.
  XACKTR_M6502_INLINE void ora(std::uint8_t v) { nz(a |= v); }
  XACKTR_M6502_INLINE void and_a(std::uint8_t v) { nz(a &= v); }  // AND ("and" is a C++ keyword)
  XACKTR_M6502_INLINE void eor(std::uint8_t v) { nz(a ^= v); }
  XACKTR_M6502_INLINE void lda(std::uint8_t v) { nz(a = v); }
  XACKTR_M6502_INLINE void ldx(std::uint8_t v) { nz(x = v); }
  XACKTR_M6502_INLINE void ldy(std::uint8_t v) { nz(y = v); }
  XACKTR_M6502_INLINE void add(std::uint8_t v) {  // binary A + v + C
    const unsigned t = a + v + fc;
    fv = static_cast<std::uint8_t>(((~(a ^ v) & (a ^ t)) >> 7) & 1);
    fc = static_cast<std::uint8_t>(t >> 8);
    nz(a = static_cast<std::uint8_t>(t));
  }
  XACKTR_M6502_INLINE void decimal(DecimalResult r) {
    a = r.a;
    fn = r.n;
    fz = r.z;
    fc = r.c;
    fv = r.v;
  }
  XACKTR_M6502_INLINE void adc(std::uint8_t v) {
    if (fd == 0) [[likely]] {
      add(v);
    } else {
      decimal(adc_decimal(a, v, fc));
    }
  }
  XACKTR_M6502_INLINE void sbc(std::uint8_t v) {
    if (fd == 0) [[likely]] {
      add(static_cast<std::uint8_t>(~v));
    } else {
      decimal(sbc_decimal(a, v, fc));
    }
  }
  XACKTR_M6502_INLINE void compare(std::uint8_t reg, std::uint8_t v) {
    fc = reg >= v;
    nz(static_cast<std::uint8_t>(reg - v));
  }
  XACKTR_M6502_INLINE void cmp(std::uint8_t v) { compare(a, v); }
  XACKTR_M6502_INLINE void cpx(std::uint8_t v) { compare(x, v); }
  XACKTR_M6502_INLINE void cpy(std::uint8_t v) { compare(y, v); }
  XACKTR_M6502_INLINE void bit(std::uint8_t v) {
    fz = a & v;
    fn = v;
    fv = (v >> 6) & 1;
  }
  // Read-modify-write operations: the new value.
  XACKTR_M6502_INLINE std::uint8_t asl(std::uint8_t v) {
    fc = v >> 7;
    nz(v = static_cast<std::uint8_t>(v << 1));
    return v;
  }
  XACKTR_M6502_INLINE std::uint8_t lsr(std::uint8_t v) {
    fc = v & 1;
    nz(v = v >> 1);
    return v;
  }
  XACKTR_M6502_INLINE std::uint8_t rol(std::uint8_t v) {
    const auto r = static_cast<std::uint8_t>((v << 1) | fc);
    fc = v >> 7;
    nz(r);
    return r;
  }
  XACKTR_M6502_INLINE std::uint8_t ror(std::uint8_t v) {
    const auto r = static_cast<std::uint8_t>((v >> 1) | (fc << 7));
    fc = v & 1;
    nz(r);
    return r;
  }
  XACKTR_M6502_INLINE std::uint8_t inc(std::uint8_t v) {
    nz(++v);
    return v;
  }
  XACKTR_M6502_INLINE std::uint8_t dec(std::uint8_t v) {
    nz(--v);
    return v;
  }

  // Instruction shapes: cycles are the instruction's base count.
  using Use = void (Exec::*)(std::uint8_t);
  using Modify = std::uint8_t (Exec::*)(std::uint8_t);
  template <Use kOp>
  XACKTR_M6502_INLINE void read(std::uint16_t ea, int cycles) {
    (this->*kOp)(rd(ea));
    cyc += cycles;
  }
  template <Use kOp>
  XACKTR_M6502_INLINE void immediate() {
    (this->*kOp)(fetch());
    cyc += 2;
  }
  template <Modify kOp>
  XACKTR_M6502_INLINE void modify(std::uint16_t ea, int cycles) {  // one write of the result
    wr(ea, (this->*kOp)(rd(ea)));
    cyc += cycles;
  }
  template <Modify kOp>
  XACKTR_M6502_INLINE void modify_a() {
    a = (this->*kOp)(a);
    cyc += 2;
  }
  XACKTR_M6502_INLINE void store(std::uint16_t ea, std::uint8_t v, int cycles) {
    wr(ea, v);
    cyc += cycles;
  }
  XACKTR_M6502_INLINE void branch(bool taken) {  // +1 when taken, +1 more across a page
    const auto offset = static_cast<std::int8_t>(fetch());
    if (!taken) {
      cyc += 2;
      return;
    }
    const auto target = static_cast<std::uint16_t>(pc + offset);
    cyc += 3 + (((target ^ pc) >> 8) & 1);
    pc = target;
  }
  XACKTR_M6502_INLINE void implied() { cyc += 2; }
  // A transfer or increment: the new register value sets N and Z.
  XACKTR_M6502_INLINE void implied_nz(std::uint8_t& reg, std::uint8_t v) {
    nz(reg = v);
    cyc += 2;
  }

  // IRQ, NMI and BRK: push PC and P (B set for BRK), I = 1, PC from the vector, 7 cycles, and no
  // interrupt poll before the handler's first instruction.
  XACKTR_M6502_INLINE void interrupt(std::uint16_t vector, std::uint8_t b_flag) {
    push(pc >> 8);
    push(pc & 0xFF);
    push(pack_p() | b_flag);
    fi = 1;
    pc = word(vector, vector + 1U);
    cyc += 7;
    poll = kPollNone;
  }
  // PLP and RTI restore P; PLP (and CLI, SEI) change I only after the next interrupt poll.
  XACKTR_M6502_INLINE void delayed_i(std::uint8_t old_i) {
    if (fi != old_i) poll = old_i != 0 ? kPollIrqMasked : kPollIrqUnmasked;
  }
  XACKTR_M6502_INLINE void jsr() {  // low byte, push return address - 1, then high byte (the chip's order)
    const std::uint8_t lo = fetch();
    push(pc >> 8);
    push(pc & 0xFF);
    pc = static_cast<std::uint16_t>(lo | (rd(pc) << 8));
    cyc += 6;
  }
  XACKTR_M6502_INLINE void jmp_indirect() {  // JMP ($xxFF) takes the high byte from $xx00
    const std::uint16_t p = abs();
    pc = word(p, (p & 0xFF00U) | ((p + 1U) & 0xFFU));
    cyc += 5;
  }
  XACKTR_M6502_INLINE void rts() {
    const std::uint8_t lo = pull();
    pc = static_cast<std::uint16_t>((lo | (pull() << 8)) + 1);
    cyc += 6;
  }
  XACKTR_M6502_INLINE void rti() {
    unpack_p(pull());
    const std::uint8_t lo = pull();
    pc = static_cast<std::uint16_t>(lo | (pull() << 8));
    cyc += 6;
  }

  XACKTR_M6502_INLINE bool execute(std::uint8_t opcode);
};

// One documented instruction (its opcode fetched); false for an undocumented opcode, with PC back
// on it. One line per opcode, in opcode order within each group.
template <typename Bus>
XACKTR_M6502_INLINE bool Exec<Bus>::execute(std::uint8_t opcode) {
  using E = Exec;
  switch (opcode) {
    // clang-format off
    // ORA, AND, EOR, ADC, LDA, CMP, SBC: ($zp,X) zp #imm abs ($zp),Y zp,X abs,Y abs,X
    case 0x01: read<&E::ora>(izx(), 6); break;      case 0x05: read<&E::ora>(zp(), 3); break;
    case 0x09: immediate<&E::ora>(); break;         case 0x0D: read<&E::ora>(abs(), 4); break;
    case 0x11: read<&E::ora>(izy_r(), 5); break;    case 0x15: read<&E::ora>(zpx(), 4); break;
    case 0x19: read<&E::ora>(abs_r(y), 4); break;   case 0x1D: read<&E::ora>(abs_r(x), 4); break;
    case 0x21: read<&E::and_a>(izx(), 6); break;    case 0x25: read<&E::and_a>(zp(), 3); break;
    case 0x29: immediate<&E::and_a>(); break;       case 0x2D: read<&E::and_a>(abs(), 4); break;
    case 0x31: read<&E::and_a>(izy_r(), 5); break;  case 0x35: read<&E::and_a>(zpx(), 4); break;
    case 0x39: read<&E::and_a>(abs_r(y), 4); break; case 0x3D: read<&E::and_a>(abs_r(x), 4); break;
    case 0x41: read<&E::eor>(izx(), 6); break;      case 0x45: read<&E::eor>(zp(), 3); break;
    case 0x49: immediate<&E::eor>(); break;         case 0x4D: read<&E::eor>(abs(), 4); break;
    case 0x51: read<&E::eor>(izy_r(), 5); break;    case 0x55: read<&E::eor>(zpx(), 4); break;
    case 0x59: read<&E::eor>(abs_r(y), 4); break;   case 0x5D: read<&E::eor>(abs_r(x), 4); break;
    case 0x61: read<&E::adc>(izx(), 6); break;      case 0x65: read<&E::adc>(zp(), 3); break;
    case 0x69: immediate<&E::adc>(); break;         case 0x6D: read<&E::adc>(abs(), 4); break;
    case 0x71: read<&E::adc>(izy_r(), 5); break;    case 0x75: read<&E::adc>(zpx(), 4); break;
    case 0x79: read<&E::adc>(abs_r(y), 4); break;   case 0x7D: read<&E::adc>(abs_r(x), 4); break;
    case 0xA1: read<&E::lda>(izx(), 6); break;      case 0xA5: read<&E::lda>(zp(), 3); break;
    case 0xA9: immediate<&E::lda>(); break;         case 0xAD: read<&E::lda>(abs(), 4); break;
    case 0xB1: read<&E::lda>(izy_r(), 5); break;    case 0xB5: read<&E::lda>(zpx(), 4); break;
    case 0xB9: read<&E::lda>(abs_r(y), 4); break;   case 0xBD: read<&E::lda>(abs_r(x), 4); break;
    case 0xC1: read<&E::cmp>(izx(), 6); break;      case 0xC5: read<&E::cmp>(zp(), 3); break;
    case 0xC9: immediate<&E::cmp>(); break;         case 0xCD: read<&E::cmp>(abs(), 4); break;
    case 0xD1: read<&E::cmp>(izy_r(), 5); break;    case 0xD5: read<&E::cmp>(zpx(), 4); break;
    case 0xD9: read<&E::cmp>(abs_r(y), 4); break;   case 0xDD: read<&E::cmp>(abs_r(x), 4); break;
    case 0xE1: read<&E::sbc>(izx(), 6); break;      case 0xE5: read<&E::sbc>(zp(), 3); break;
    case 0xE9: immediate<&E::sbc>(); break;         case 0xED: read<&E::sbc>(abs(), 4); break;
    case 0xF1: read<&E::sbc>(izy_r(), 5); break;    case 0xF5: read<&E::sbc>(zpx(), 4); break;
    case 0xF9: read<&E::sbc>(abs_r(y), 4); break;   case 0xFD: read<&E::sbc>(abs_r(x), 4); break;
    // STA, STX, STY (stores never take the page-crossing cycle)
    case 0x81: store(izx(), a, 6); break;           case 0x85: store(zp(), a, 3); break;
    case 0x8D: store(abs(), a, 4); break;           case 0x91: store(izy_w(), a, 6); break;
    case 0x95: store(zpx(), a, 4); break;           case 0x99: store(abs_w(y), a, 5); break;
    case 0x9D: store(abs_w(x), a, 5); break;
    case 0x86: store(zp(), x, 3); break;            case 0x8E: store(abs(), x, 4); break;
    case 0x96: store(zpy(), x, 4); break;
    case 0x84: store(zp(), y, 3); break;            case 0x8C: store(abs(), y, 4); break;
    case 0x94: store(zpx(), y, 4); break;
    // LDX, LDY, CPX, CPY, BIT
    case 0xA2: immediate<&E::ldx>(); break;         case 0xA6: read<&E::ldx>(zp(), 3); break;
    case 0xAE: read<&E::ldx>(abs(), 4); break;      case 0xB6: read<&E::ldx>(zpy(), 4); break;
    case 0xBE: read<&E::ldx>(abs_r(y), 4); break;
    case 0xA0: immediate<&E::ldy>(); break;         case 0xA4: read<&E::ldy>(zp(), 3); break;
    case 0xAC: read<&E::ldy>(abs(), 4); break;      case 0xB4: read<&E::ldy>(zpx(), 4); break;
    case 0xBC: read<&E::ldy>(abs_r(x), 4); break;
    case 0xE0: immediate<&E::cpx>(); break;         case 0xE4: read<&E::cpx>(zp(), 3); break;
    case 0xEC: read<&E::cpx>(abs(), 4); break;
    case 0xC0: immediate<&E::cpy>(); break;         case 0xC4: read<&E::cpy>(zp(), 3); break;
    case 0xCC: read<&E::cpy>(abs(), 4); break;
    case 0x24: read<&E::bit>(zp(), 3); break;       case 0x2C: read<&E::bit>(abs(), 4); break;
    // ASL, ROL, LSR, ROR (A zp abs zp,X abs,X), DEC, INC (zp abs zp,X abs,X)
    case 0x0A: modify_a<&E::asl>(); break;          case 0x06: modify<&E::asl>(zp(), 5); break;
    case 0x0E: modify<&E::asl>(abs(), 6); break;    case 0x16: modify<&E::asl>(zpx(), 6); break;
    case 0x1E: modify<&E::asl>(abs_w(x), 7); break;
    case 0x2A: modify_a<&E::rol>(); break;          case 0x26: modify<&E::rol>(zp(), 5); break;
    case 0x2E: modify<&E::rol>(abs(), 6); break;    case 0x36: modify<&E::rol>(zpx(), 6); break;
    case 0x3E: modify<&E::rol>(abs_w(x), 7); break;
    case 0x4A: modify_a<&E::lsr>(); break;          case 0x46: modify<&E::lsr>(zp(), 5); break;
    case 0x4E: modify<&E::lsr>(abs(), 6); break;    case 0x56: modify<&E::lsr>(zpx(), 6); break;
    case 0x5E: modify<&E::lsr>(abs_w(x), 7); break;
    case 0x6A: modify_a<&E::ror>(); break;          case 0x66: modify<&E::ror>(zp(), 5); break;
    case 0x6E: modify<&E::ror>(abs(), 6); break;    case 0x76: modify<&E::ror>(zpx(), 6); break;
    case 0x7E: modify<&E::ror>(abs_w(x), 7); break;
    case 0xC6: modify<&E::dec>(zp(), 5); break;     case 0xCE: modify<&E::dec>(abs(), 6); break;
    case 0xD6: modify<&E::dec>(zpx(), 6); break;    case 0xDE: modify<&E::dec>(abs_w(x), 7); break;
    case 0xE6: modify<&E::inc>(zp(), 5); break;     case 0xEE: modify<&E::inc>(abs(), 6); break;
    case 0xF6: modify<&E::inc>(zpx(), 6); break;    case 0xFE: modify<&E::inc>(abs_w(x), 7); break;
    // Branches: BPL BMI BVC BVS BCC BCS BNE BEQ
    case 0x10: branch((fn & 0x80) == 0); break;     case 0x30: branch((fn & 0x80) != 0); break;
    case 0x50: branch(fv == 0); break;              case 0x70: branch(fv != 0); break;
    case 0x90: branch(fc == 0); break;              case 0xB0: branch(fc != 0); break;
    case 0xD0: branch(fz != 0); break;              case 0xF0: branch(fz == 0); break;
    // Transfers, increments, flags, NOP
    case 0xAA: implied_nz(x, a); break;             case 0x8A: implied_nz(a, x); break;
    case 0xA8: implied_nz(y, a); break;             case 0x98: implied_nz(a, y); break;
    case 0xBA: implied_nz(x, s); break;             case 0x9A: s = x; implied(); break;
    case 0xE8: implied_nz(x, x + 1); break;         case 0xC8: implied_nz(y, y + 1); break;
    case 0xCA: implied_nz(x, x - 1); break;         case 0x88: implied_nz(y, y - 1); break;
    case 0x18: fc = 0; implied(); break;            case 0x38: fc = 1; implied(); break;
    case 0xD8: fd = 0; implied(); break;            case 0xF8: fd = 1; implied(); break;
    case 0xB8: fv = 0; implied(); break;            case 0xEA: implied(); break;
    case 0x58: { const std::uint8_t old_i = fi; fi = 0; delayed_i(old_i); implied(); break; }  // CLI
    case 0x78: { const std::uint8_t old_i = fi; fi = 1; delayed_i(old_i); implied(); break; }  // SEI
    // Stack
    case 0x48: push(a); cyc += 3; break;            case 0x08: push(pack_p() | 0x10); cyc += 3; break;
    case 0x68: nz(a = pull()); cyc += 4; break;
    case 0x28: { const std::uint8_t old_i = fi; unpack_p(pull()); delayed_i(old_i); cyc += 4; break; }  // PLP
    // Jumps, subroutines, interrupts
    case 0x4C: pc = abs(); cyc += 3; break;         case 0x6C: jmp_indirect(); break;
    case 0x20: jsr(); break;                        case 0x60: rts(); break;
    case 0x00: ++pc; interrupt(0xFFFE, 0x10); break;  // BRK: a 2-byte instruction
    case 0x40: rti(); break;
    // clang-format on
    default:  // undocumented: the CPU jams with PC on the opcode
      --pc;
      return false;
  }
  return true;
}

#undef XACKTR_M6502_INLINE

}  // namespace xacktr::emu::m6502_detail
