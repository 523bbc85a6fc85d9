#include "xacktr/emu/console_machine.h"

#include <algorithm>
#include <cstring>

#include "xacktr/core/error.h"

namespace xacktr::emu {

using namespace hw;

std::uint8_t ConsoleBus::read_io(std::uint16_t address) noexcept {
  switch (address) {
    case kRegStatus: {
      const std::uint8_t value = memory_[kRegStatus];
      if ((value & kStatusVblank) != 0) {
        memory_[kRegStatus] = static_cast<std::uint8_t>(value & ~kStatusVblank);
        update_irq();
      }
      return value;
    }
    case kRegProbeTile: {
      const unsigned x = memory_[kRegProbeX];
      const unsigned y = memory_[kRegProbeY];
      if (x >= static_cast<unsigned>(kScreenWidth) || y >= static_cast<unsigned>(kScreenHeight)) return 0;
      const auto map = static_cast<std::uint16_t>(memory_[kRegMapBase] << 8U);
      return memory_[static_cast<std::uint16_t>(map + (y >> 3U) * kMapStride + (x >> 3U))];
    }
    case kRegHalt:
      return 0;
    default:
      return memory_[address];
  }
}

void ConsoleBus::write_io(std::uint16_t address, std::uint8_t value) noexcept {
  switch (address) {
    case kRegHalt:
      halted_ = true;
      cpu_->request_stop();
      return;
    case kRegCtrl:
      memory_[address] = value;
      update_irq();
      return;
    case kRegStatus:
    case kRegJoy:
    case kRegSeed:
    case kRegSeed + 1:
    case kRegSeed + 2:
    case kRegSeed + 3:
    case kRegFrame:
    case kRegFrame + 1:
    case kRegProbeTile:
    case kRegSprCol:
    case kRegBgCol:
      return;  // read-only
    default:
      if (memory_[address] != value) {
        memory_[address] = value;
        video_->note_write(address);
      }
  }
}

void ConsoleBus::update_irq() noexcept {
  cpu_->set_irq((memory_[kRegCtrl] & kCtrlIrq) != 0 && (memory_[kRegStatus] & kStatusVblank) != 0);
}

ConsoleMachine::ConsoleMachine(const Cartridge& cart) {
  bus_.cpu_ = &cpu_;
  bus_.video_ = &video_;
  std::memcpy(bus_.memory_.data() + cart.load_address, cart.rom.data(), cart.rom.size());
  const std::uint16_t vectors[3] = {cart.nmi_vector, cart.reset_vector, cart.irq_vector};
  for (int i = 0; i < 3; ++i) {
    bus_.memory_[0xFFFAU + 2U * static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(vectors[i] & 0xFFU);
    bus_.memory_[0xFFFBU + 2U * static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(vectors[i] >> 8U);
  }
  power_on(0);
}

void ConsoleMachine::power_on(std::uint64_t seed) noexcept {
  std::memset(bus_.memory_.data(), 0, kRamSize);
  std::memset(bus_.memory_.data() + kIoBase, 0, 256);
  for (int i = 0; i < 4; ++i) {
    bus_.memory_[kRegSeed + i] = static_cast<std::uint8_t>(seed >> (8U * static_cast<unsigned>(i)));
  }
  bus_.halted_ = false;
  cpu_.state() = M6502State{};
  cpu_.reset();
  frame_ = 0;
  last_busy_cycles_ = 0;
  video_.invalidate();
  picture_stale_ = true;
}

void ConsoleMachine::run_frame(std::uint8_t joystick) noexcept {
  std::uint8_t* memory = bus_.memory_.data();
  memory[kRegJoy] = joystick;
  bus_.halted_ = false;
  const std::uint64_t target = (frame_ + 1) * kFrameCycles;
  const std::uint64_t start = cpu_.state().cycles;
  while (cpu_.state().cycles < target && !bus_.halted_ && !cpu_.state().jammed) cpu_.run_until(target);
  last_busy_cycles_ = cpu_.state().cycles - std::min(start, cpu_.state().cycles);
  cpu_.state().cycles = std::max(cpu_.state().cycles, target);
  bus_.halted_ = false;

  ++frame_;
  memory[kRegFrame] = static_cast<std::uint8_t>(frame_);
  memory[kRegFrame + 1] = static_cast<std::uint8_t>(frame_ >> 8U);
  memory[kRegStatus] |= kStatusVblank;
  render();
  if ((memory[kRegCtrl] & kCtrlNmi) != 0) cpu_.trigger_nmi();
  bus_.update_irq();
}

void ConsoleMachine::render() noexcept {
  const CollisionLatches latches = video_.render(bus_.memory_.data());
  bus_.memory_[kRegSprCol] = latches.sprite;
  bus_.memory_[kRegBgCol] = latches.background;
  picture_stale_ = false;
}

const std::uint8_t* ConsoleMachine::picture() const noexcept {
  if (picture_stale_) {
    (void)video_.render(bus_.memory_.data());
    picture_stale_ = false;
  }
  return video_.rgb();
}

void ConsoleMachine::poke_ram(std::uint16_t address, std::uint8_t value) noexcept {
  if (address < kRamSize) bus_.write(address, value);
}

void ConsoleMachine::save(ByteWriter& writer) const {
  const M6502State& s = cpu_.state();
  writer.put(s.pc);
  writer.put(s.a);
  writer.put(s.x);
  writer.put(s.y);
  writer.put(s.s);
  writer.put(s.p);
  writer.put(static_cast<std::uint8_t>(s.irq_line));
  writer.put(static_cast<std::uint8_t>(s.nmi_pending));
  writer.put(static_cast<std::uint8_t>(s.jammed));
  writer.put(s.int_poll);
  writer.put(s.cycles);
  writer.put(frame_);
  const std::uint8_t* ram = bus_.memory_.data();
  constexpr std::size_t kPages = kRamSize / 256;
  std::uint32_t mask = 0;
  for (std::size_t page = 0; page < kPages; ++page) {
    const std::uint8_t* p = ram + page * 256;
    std::uint64_t any = 0;
    for (std::size_t i = 0; i < 256; i += 8) {
      std::uint64_t word;
      std::memcpy(&word, p + i, 8);
      any |= word;
    }
    if (any != 0) mask |= 1U << page;
  }
  writer.put(mask);
  for (std::size_t page = 0; page < kPages; ++page) {
    if ((mask >> page) & 1U) writer.put_bytes(std::span(ram + page * 256, 256));
  }
  writer.put_bytes(std::span(ram + kIoBase, 256));
}

ConsoleMachine::Saved ConsoleMachine::parse(ByteReader& reader) {
  Saved saved;
  M6502State& s = saved.cpu;
  s.pc = reader.get<std::uint16_t>();
  s.a = reader.get<std::uint8_t>();
  s.x = reader.get<std::uint8_t>();
  s.y = reader.get<std::uint8_t>();
  s.s = reader.get<std::uint8_t>();
  s.p = reader.get<std::uint8_t>();
  s.irq_line = reader.get_in_range<std::uint8_t>(0, 1, "CPU IRQ line") != 0;
  s.nmi_pending = reader.get_in_range<std::uint8_t>(0, 1, "CPU NMI latch") != 0;
  s.jammed = reader.get_in_range<std::uint8_t>(0, 1, "CPU jam flag") != 0;
  s.int_poll = reader.get_in_range<std::uint8_t>(0, M6502State::kPollNone, "CPU interrupt poll mode");
  s.cycles = reader.get<std::uint64_t>();
  saved.frame = reader.get_in_range<std::uint64_t>(0, std::uint64_t{1} << 40U, "frame counter");
  if (s.cycles < saved.frame * kFrameCycles || s.cycles > saved.frame * kFrameCycles + 7) {
    reader.fail("CPU cycle count " + std::to_string(s.cycles) + " does not fit frame " + std::to_string(saved.frame));
  }
  const auto mask = reader.get<std::uint32_t>();
  for (std::size_t page = 0; page < kRamSize / 256; ++page) {
    if ((mask >> page) & 1U) reader.get_array(std::span(saved.ram.data() + page * 256, 256), "RAM page");
  }
  reader.get_array(std::span<std::uint8_t>(saved.io), "I/O page");
  return saved;
}

void ConsoleMachine::apply(const Saved& saved) noexcept {
  cpu_.state() = saved.cpu;
  std::memcpy(bus_.memory_.data(), saved.ram.data(), kRamSize);
  std::memcpy(bus_.memory_.data() + kIoBase, saved.io.data(), 256);
  frame_ = saved.frame;
  bus_.halted_ = false;
  last_busy_cycles_ = 0;
  video_.invalidate();
  picture_stale_ = true;
}

}  // namespace xacktr::emu
