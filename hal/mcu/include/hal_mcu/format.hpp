// Number formatting for the bare-metal reports (no stdio on the MCU: newlib's printf would pull
// in the heap, which the link refuses).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/log.hpp"

namespace hal_mcu {

/// v in scientific notation with `digits` decimals, e.g. 1.25e-13 ("0" for zero, "nan", "inf").
template <std::size_t N>
hal::LogLine<N>& sci(hal::LogLine<N>& line, double v, int digits = 2) {
  if (v != v) return line.str("nan");
  if (v < 0.0) {
    line.chr('-');
    v = -v;
  }
  if (v == 0.0) return line.str("0");
  if (v > 1e300) return line.str("inf");
  int e = 0;
  while (v >= 10.0) {
    v /= 10.0;
    ++e;
  }
  while (v < 1.0) {
    v *= 10.0;
    --e;
  }
  double scale = 1.0;
  for (int i = 0; i < digits; ++i) scale *= 10.0;
  if (v * scale + 0.5 >= 10.0 * scale) {  // rounding carries into the next decade
    v /= 10.0;
    ++e;
  }
  line.fixed(v, digits).chr('e');
  return line.i64(e);
}

}  // namespace hal_mcu
