// The force-sensor node of the seed 002 contact scenarios: one classical CAN frame per control
// cycle with the force on the arm's tip, sent by the plant (plant_sim/arm2_plant, when
// plant.contact is on) right after SYNC and before the drives' feedback, read by the
// arm2-impedance image (only the torque-based baseline uses it). Defined here, next to its
// reader, not in the shared drive protocol table: it is this robot's sensor, not a drive frame.
//
//   id 0x1A0 (11 bit; outside every drive range of the protocol table: 0x180 + n and
//   0x200 + n use n = 1..8), DLC 8, classical CAN:
//   byte 0     CRC-8 SAE J1850 (protocol/crc.hpp) over the id (low byte, high byte) and
//              bytes 1..7, like the drive frames' E2E protection
//   byte 1     bits 0-3 alive counter (0..15, +1 per frame), bit 4 in contact, bit 5 a force
//              component saturated, bits 6-7 zero
//   bytes 2-3  F_x on the tip, int16 little-endian, 1/32 N per count (range +-1024 N)
//   bytes 4-5  F_y on the tip, same format
//   bytes 6-7  zero
// A frame with a bad CRC, another length or an unchanged counter is rejected (counted).
#pragma once

#include <cmath>
#include <cstdint>

#include "hal/can.hpp"
#include "protocol/crc.hpp"

namespace force_sensor {

inline constexpr std::uint32_t kCanId = 0x1A0;
inline constexpr double kNewtonPerCount = 1.0 / 32.0;

struct Reading {
  double fx = 0.0;  ///< N
  double fy = 0.0;  ///< N
  bool contact = false;
  bool saturated = false;
  std::uint8_t counter = 0;
};

[[nodiscard]] inline std::uint8_t frame_crc(const hal::CanFrame& f) {
  std::uint8_t buf[9];
  buf[0] = static_cast<std::uint8_t>(f.id & 0xFFU);
  buf[1] = static_cast<std::uint8_t>((f.id >> 8) & 0xFFU);
  for (int i = 1; i < 8; ++i) buf[i + 1] = f.data[i];
  return protocol::crc8_sae_j1850(buf);
}

[[nodiscard]] inline std::int16_t to_counts(double n, bool& saturated) {
  const double c = std::round(n / kNewtonPerCount);
  if (!(c <= 32767.0)) {
    saturated = true;
    return c != c ? 0 : 32767;
  }
  if (c < -32768.0) {
    saturated = true;
    return -32768;
  }
  return static_cast<std::int16_t>(c);
}

inline void encode(const Reading& r, hal::CanFrame& f) {
  f = hal::CanFrame{};
  f.id = kCanId;
  f.len = 8;
  bool sat = false;
  const std::int16_t x = to_counts(r.fx, sat);
  const std::int16_t y = to_counts(r.fy, sat);
  f.data[1] = static_cast<std::uint8_t>((r.counter & 0x0FU) | (r.contact ? 0x10U : 0U) |
                                        (sat ? 0x20U : 0U));
  const auto ux = static_cast<std::uint16_t>(x);
  const auto uy = static_cast<std::uint16_t>(y);
  f.data[2] = static_cast<std::uint8_t>(ux & 0xFFU);
  f.data[3] = static_cast<std::uint8_t>(ux >> 8);
  f.data[4] = static_cast<std::uint8_t>(uy & 0xFFU);
  f.data[5] = static_cast<std::uint8_t>(uy >> 8);
  f.data[0] = frame_crc(f);
}

enum class Decode { kOk, kNotMine, kBadLength, kBadCrc, kRepeated };

/// Decodes a frame of id kCanId; `last_counter` < 0 accepts any counter (first frame).
inline Decode decode(const hal::CanFrame& f, int last_counter, Reading& out) {
  if (f.id != kCanId || f.extended()) return Decode::kNotMine;
  if (f.len != 8 || f.fd()) return Decode::kBadLength;
  if (frame_crc(f) != f.data[0]) return Decode::kBadCrc;
  const std::uint8_t counter = f.data[1] & 0x0FU;
  if (last_counter >= 0 && counter == static_cast<std::uint8_t>(last_counter)) {
    return Decode::kRepeated;
  }
  const auto x =
      static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[2] | (f.data[3] << 8)));
  const auto y =
      static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[4] | (f.data[5] << 8)));
  out.fx = x * kNewtonPerCount;
  out.fy = y * kNewtonPerCount;
  out.contact = (f.data[1] & 0x10U) != 0U;
  out.saturated = (f.data[1] & 0x20U) != 0U;
  out.counter = counter;
  return Decode::kOk;
}

}  // namespace force_sensor
