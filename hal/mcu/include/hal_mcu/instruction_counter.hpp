// Instruction counting on the mps2 boards under qemu-system-arm.
//
// The DWT cycle counter is not modelled by qemu (it reads 0). SysTick is: clocked from the core
// clock (25 MHz on the mps2 boards), it counts virtual time, and with qemu's `-icount shift=0`
// (tools/mcu-run passes it) virtual time advances exactly 1 ns per executed instruction. So one
// SysTick tick is 40 instructions, and the counts are the same on every run. The resolution is
// one tick (40 instructions) per measurement; calibrate() checks the conversion with a loop of
// known length. These are instructions, not cycles: see the README's timing section for the
// cycles-per-instruction assumption of the time estimates.
#pragma once

#include <cstdint>

#include "hal/log.hpp"

namespace hal_mcu {

class InstructionCounter {
 public:
  static constexpr std::uint32_t kInstructionsPerTick = 40;  ///< 1 ns per instruction, 25 MHz

  /// Start SysTick free-running (24-bit, core clock, no interrupt).
  static void start() {
    *reg(0xE000E014U) = 0x00FFFFFFU;  // reload
    *reg(0xE000E018U) = 0U;           // current value
    *reg(0xE000E010U) = 0x5U;         // enable, core clock
  }
  [[nodiscard]] static std::uint32_t now() { return *reg(0xE000E018U); }
  /// Instructions between two now() readings (the counter counts down; at most 2^24 ticks).
  [[nodiscard]] static std::uint64_t instructions(std::uint32_t a, std::uint32_t b) {
    return static_cast<std::uint64_t>((a - b) & 0x00FFFFFFU) * kInstructionsPerTick;
  }
  /// Instructions counted for a loop of exactly 2 * 20000 instructions (expect 40000, within a
  /// tick plus the few instructions around the loop).
  static std::uint64_t calibrate() {
    const std::uint32_t a = now();
    std::uint32_t r = 20000;
    __asm__ volatile(
        "1: subs %0, %0, #1\n"
        "   bne 1b\n"
        : "+r"(r));
    return instructions(a, now());
  }

 private:
  static volatile std::uint32_t* reg(std::uint32_t addr) {
    return reinterpret_cast<volatile std::uint32_t*>(addr);
  }
};

/// Replay probe (mcu_golden/replay.hpp): instructions per bracketed call, total and maximum.
struct InstructionProbe {
  std::uint32_t t0 = 0;
  std::uint64_t total = 0;
  std::uint64_t max = 0;
  std::uint64_t min = ~std::uint64_t{0};
  std::uint64_t count = 0;
  void begin() { t0 = InstructionCounter::now(); }
  void end() {
    const std::uint64_t n = InstructionCounter::instructions(t0, InstructionCounter::now());
    total += n;
    if (n > max) max = n;
    if (n < min) min = n;
    ++count;
  }
  [[nodiscard]] std::uint64_t mean() const { return count != 0U ? total / count : 0U; }
};

/// Every counting image starts with this: SysTick started and checked with calibrate() (the
/// 40000-instruction loop must count 40000 to 40200: one tick plus the loop's own frame). Prints
/// the count on log; false (an error line) when the counter does not count instructions, e.g.
/// qemu run without -icount shift=0. The images then exit with status 3.
inline bool start_instruction_counter(hal::LogSink& log) {
  InstructionCounter::start();
  const std::uint64_t cal = InstructionCounter::calibrate();
  const bool ok = cal >= 40000U && cal <= 40200U;
  hal::LogLine<96> line;
  line.str("calibration: 40000-instruction loop = ").u64(cal).str(" counted instructions");
  line.emit(log, ok ? hal::LogLevel::kInfo : hal::LogLevel::kError);
  return ok;
}

/// The cost of one step in double and in float (the float-beside-double images):
/// "double mean M max X instructions; float mean M max X" appended to a hal::LogLine.
template <class Line>
Line& append_double_float_cost(Line& line, const InstructionProbe& d, const InstructionProbe& f) {
  line.str("double mean ").u64(d.mean()).str(" max ").u64(d.max);
  line.str(" instructions; float mean ").u64(f.mean()).str(" max ").u64(f.max);
  return line;
}

}  // namespace hal_mcu
