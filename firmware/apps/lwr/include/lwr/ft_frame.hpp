// The force/torque sensor frame of the LWR4+ set-up (seed 004): the wrench the human applies at
// the tool, measured by an F/T sensor node on the drive bus. Defined here, next to the image
// that reads it, and not in the drive protocol table (firmware/protocol/frames.hpp): it is a
// sensor of this machine, not a drive frame. Used by the firmware image (decoder) and by the
// plant's sensor node (encoder). OS-free, heap-free.
//
//   frame     id      dir   bytes  kind    E2E                      period  content
//   FtWrench  0x3A0   S->C  24     FD+BRS  CRC-16 + 8 bit counter   1 ms    wrench at the tool
//
// Byte layout (little-endian):
//   [0..1]   CRC-16 CCITT-FALSE of the E2E profile kCrc16Counter8, data id 0x3A0
//   [2]      counter 0..255 (+1 per frame)
//   [3]      flags: bit 0 a component was saturated by the encoder, bit 1 the sensor reports an
//            overload (|F| > its range); bits 2-7 reserved 0
//   [4..12]  force  Fx, Fy, Fz: signed 24-bit, Q12.12 [N]   (resolution 2^-12 N = 0.244 mN,
//            range [-2048, 2048) N)
//   [13..21] torque Mx, My, Mz: signed 24-bit, Q8.16 [N m]  (resolution 2^-16 N m = 15.3 uN m,
//            range [-128, 128) N m)
//   [22..23] reserved 0
// Values are rounded to nearest; a value outside the range is saturated and flagged (never
// silent). The wrench is the one the hand applies to the tool, expressed in the robot's base
// frame, with its moment taken about the tool centre point (the sensor node transforms its own
// reading: the controller needs no sensor-frame calibration).
//
// Timing: the sensor node sends one frame per control cycle right after SYNC (in lockstep the
// plant, which is the time master, sends it between SYNC and the drive feedback), so the
// controller has the wrench sampled at SYNC k when it computes cycle k.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "hal/can.hpp"
#include "protocol/e2e.hpp"

namespace lwr {

inline constexpr std::uint32_t kFtWrenchId = 0x3A0;
inline constexpr std::uint8_t kFtWrenchLength = 24;
inline constexpr double kFtForceLsb = 1.0 / 4096.0;    ///< Q12.12 [N]
inline constexpr double kFtTorqueLsb = 1.0 / 65536.0;  ///< Q8.16 [N m]
inline constexpr std::int32_t kInt24Max = (1 << 23) - 1;
inline constexpr std::int32_t kInt24Min = -(1 << 23);

enum FtFlag : std::uint8_t {
  kFtSaturated = 1U << 0,
  kFtOverload = 1U << 1,
};

struct FtWrench {
  double force[3] = {0.0, 0.0, 0.0};   ///< [N], base frame
  double torque[3] = {0.0, 0.0, 0.0};  ///< [N m], about the tool centre point, base frame
  std::uint8_t flags = 0;
};

/// value / lsb rounded to nearest (ties away from zero), saturated to 24 bits; sets *saturated.
[[nodiscard]] inline std::int32_t ft_quantize(double value, double lsb, bool* saturated) {
  if (!std::isfinite(value)) {
    *saturated = true;
    return value > 0.0 ? kInt24Max : (value < 0.0 ? kInt24Min : 0);
  }
  const double counts = std::round(value / lsb);
  if (counts > static_cast<double>(kInt24Max)) {
    *saturated = true;
    return kInt24Max;
  }
  if (counts < static_cast<double>(kInt24Min)) {
    *saturated = true;
    return kInt24Min;
  }
  return static_cast<std::int32_t>(counts);
}

inline void ft_put24(std::uint8_t* p, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  p[0] = static_cast<std::uint8_t>(u & 0xFFU);
  p[1] = static_cast<std::uint8_t>((u >> 8) & 0xFFU);
  p[2] = static_cast<std::uint8_t>((u >> 16) & 0xFFU);
}

[[nodiscard]] inline std::int32_t ft_get24(const std::uint8_t* p) {
  std::uint32_t u = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                    (static_cast<std::uint32_t>(p[2]) << 16);
  if ((u & 0x800000U) != 0U) u |= 0xFF000000U;  // sign extension
  return static_cast<std::int32_t>(u);
}

/// The E2E protector / checker of the frame (data id = the CAN id).
[[nodiscard]] inline protocol::E2eProtector make_ft_protector() {
  return protocol::E2eProtector(protocol::E2eProfile::kCrc16Counter8,
                                static_cast<std::uint16_t>(kFtWrenchId));
}
[[nodiscard]] inline protocol::E2eChecker make_ft_checker() {
  return protocol::E2eChecker(protocol::E2eProfile::kCrc16Counter8,
                              static_cast<std::uint16_t>(kFtWrenchId), kFtWrenchLength);
}

/// Encode `w` (its overload flag is kept, the saturation flag is set by the encoder) into a
/// complete protected frame. Returns true when nothing was saturated.
inline bool encode_ft_wrench(const FtWrench& w, protocol::E2eProtector& protector,
                             hal::CanFrame& f) {
  f = hal::CanFrame{};
  f.id = kFtWrenchId;
  f.len = kFtWrenchLength;
  f.flags = hal::kCanFd | hal::kCanBrs;
  bool sat = false;
  for (std::size_t i = 0; i < 3; ++i) {
    ft_put24(&f.data[4 + 3 * i], ft_quantize(w.force[i], kFtForceLsb, &sat));
    ft_put24(&f.data[13 + 3 * i], ft_quantize(w.torque[i], kFtTorqueLsb, &sat));
  }
  const unsigned sat_bit = sat ? static_cast<unsigned>(kFtSaturated) : 0U;
  f.data[3] = static_cast<std::uint8_t>((w.flags & static_cast<unsigned>(kFtOverload)) | sat_bit);
  (void)protector.protect(f);
  return !sat;
}

enum class FtDecode : std::uint8_t { kOk, kNotFt, kBadFormat, kE2e };

/// Decode a received frame: checks id, kind, length, reserved bits and the E2E state.
[[nodiscard]] inline FtDecode decode_ft_wrench(const hal::CanFrame& f,
                                               protocol::E2eChecker& checker, FtWrench& out) {
  if (f.id != kFtWrenchId || f.extended()) return FtDecode::kNotFt;
  if (!f.fd() || f.len != kFtWrenchLength) return FtDecode::kBadFormat;
  if ((f.data[3] & 0xFCU) != 0U || f.data[22] != 0U || f.data[23] != 0U) {
    return FtDecode::kBadFormat;
  }
  if (!protocol::e2e_accepted(checker.check(f))) return FtDecode::kE2e;
  for (std::size_t i = 0; i < 3; ++i) {
    out.force[i] = static_cast<double>(ft_get24(&f.data[4 + 3 * i])) * kFtForceLsb;
    out.torque[i] = static_cast<double>(ft_get24(&f.data[13 + 3 * i])) * kFtTorqueLsb;
  }
  out.flags = f.data[3];
  return FtDecode::kOk;
}

}  // namespace lwr
