// Signed binary fixed-point numbers (Q formats) for FPU-less control paths and for the bus fields.
//
// Q<Int, F> stores a real value x as the integer raw = x * 2^F in a signed 32- or 64-bit integer.
// Notation: Q<int32_t, 24> is "Q8.24" (8 integer bits including the sign, 24 fraction bits),
// resolution 2^-24, range [-128, 128 - 2^-24].
//
// Rules kept by every operation in this header:
//  - rounding is to nearest, ties away from zero (2.5 LSB -> 3 LSB, -2.5 LSB -> -3 LSB);
//  - a result outside the range saturates to min() or max() and says so: every operation that can
//    saturate returns a QResult carrying kQSatHigh / kQSatLow (or kQInvalid for NaN input and
//    division by zero). There are deliberately no arithmetic operators, so nothing saturates
//    silently. QStatus collects the flags of a chain of operations (a sticky overflow flag);
//  - no heap, no exceptions, no floating point inside the integer operations (only the
//    from_/to_ conversions use float or double), constexpr throughout;
//  - 32-bit formats use a 64-bit intermediate; 64-bit formats use a portable 64x64->128-bit
//    product built from 32-bit halves (32-bit ARM GCC has no __int128), so the results are the
//    same on the host and on the MCU.
#pragma once

#include <compare>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace math {

/// Status bits of a fixed-point operation (QResult::flags, QStatus::flags).
enum QFlag : std::uint8_t {
  kQOk = 0,
  kQSatHigh = 1U << 0,  ///< the exact result was above max(): the value is max()
  kQSatLow = 1U << 1,   ///< the exact result was below min(): the value is min()
  kQInvalid = 1U << 2,  ///< NaN input (value 0) or division by zero (value min(), 0 or max())
};

/// Value plus status of one operation.
template <typename T>
struct QResult {
  T value{};
  std::uint8_t flags = kQOk;

  [[nodiscard]] constexpr bool ok() const { return flags == kQOk; }
  [[nodiscard]] constexpr bool saturated() const { return (flags & (kQSatHigh | kQSatLow)) != 0U; }
  [[nodiscard]] constexpr bool invalid() const { return (flags & kQInvalid) != 0U; }
};

/// Sticky status of a chain of operations: `QStatus st; y = st.take(add(a, b));` keeps the value
/// and ORs the flags, so one check at the end of a control step sees every saturation.
struct QStatus {
  std::uint8_t flags = kQOk;

  template <typename T>
  constexpr T take(const QResult<T>& r) {
    flags = static_cast<std::uint8_t>(flags | r.flags);
    return r.value;
  }
  [[nodiscard]] constexpr bool ok() const { return flags == kQOk; }
  [[nodiscard]] constexpr bool saturated() const { return (flags & (kQSatHigh | kQSatLow)) != 0U; }
  constexpr void clear() { flags = kQOk; }
};

/// 2^e as a double (exact for -1074 <= e <= 1023), usable in constant expressions.
[[nodiscard]] constexpr double pow2(int e) {
  double r = 1.0;
  if (e >= 0) {
    for (int i = 0; i < e; ++i) r *= 2.0;
  } else {
    for (int i = 0; i < -e; ++i) r *= 0.5;
  }
  return r;
}

/// Round x * 2^frac_bits to the nearest integer (ties away from zero) and clamp it to
/// [raw_min, raw_max]. NaN gives 0 with kQInvalid; +-infinity saturates. The scaling by a power of
/// two is exact, and the rounding works on the exact fraction (no "x + 0.5" double rounding), so
/// the result is the correctly rounded raw value for every finite input.
/// Preconditions: 0 <= frac_bits <= 126, raw_min <= 0 <= raw_max.
template <typename Float>
[[nodiscard]] constexpr QResult<std::int64_t> quantize(Float x, int frac_bits, std::int64_t raw_min,
                                                       std::int64_t raw_max) {
  static_assert(std::is_floating_point_v<Float>);
  QResult<std::int64_t> r;
  if (x != x) {
    r.value = 0;
    r.flags = kQInvalid;
    return r;
  }
  const Float s = x * static_cast<Float>(pow2(frac_bits));
  constexpr Float k2p63 = static_cast<Float>(9223372036854775808.0);  // 2^63, exact
  if (s >= k2p63) {
    r.value = raw_max;
    r.flags = kQSatHigh;
    return r;
  }
  if (s < -k2p63) {
    r.value = raw_min;
    r.flags = kQSatLow;
    return r;
  }
  // |s| < 2^63 (or s == -2^63): truncation is exact and in range; for |s| >= 2^52 (2^23 for
  // float) s is already an integer, so the increment below cannot overflow.
  std::int64_t t = static_cast<std::int64_t>(s);
  const Float frac = s - static_cast<Float>(t);  // exact: the fraction of a float is a float
  if (frac >= static_cast<Float>(0.5)) {
    ++t;
  } else if (frac <= static_cast<Float>(-0.5)) {
    --t;
  }
  if (t > raw_max) {
    r.value = raw_max;
    r.flags = kQSatHigh;
  } else if (t < raw_min) {
    r.value = raw_min;
    r.flags = kQSatLow;
  } else {
    r.value = t;
  }
  return r;
}

namespace detail {

/// |v| as an unsigned value (INT64_MIN -> 2^63).
[[nodiscard]] constexpr std::uint64_t magnitude(std::int64_t v) {
  return v < 0 ? ~static_cast<std::uint64_t>(v) + 1U : static_cast<std::uint64_t>(v);
}

/// Build a saturated Int from sign and magnitude, recording the saturation in `flags`.
template <typename Int>
[[nodiscard]] constexpr Int pack(bool negative, std::uint64_t mag, std::uint8_t& flags) {
  constexpr std::uint64_t kPosLimit = static_cast<std::uint64_t>(std::numeric_limits<Int>::max());
  constexpr std::uint64_t kNegLimit = kPosLimit + 1U;
  if (!negative || mag == 0U) {
    if (mag > kPosLimit) {
      flags = static_cast<std::uint8_t>(flags | kQSatHigh);
      return std::numeric_limits<Int>::max();
    }
    return static_cast<Int>(mag);
  }
  if (mag >= kNegLimit) {
    if (mag > kNegLimit) flags = static_cast<std::uint8_t>(flags | kQSatLow);
    return std::numeric_limits<Int>::min();
  }
  return static_cast<Int>(-static_cast<Int>(mag));
}

/// mag / 2^shift rounded half up (on a magnitude: ties away from zero). 0 <= shift <= 63.
[[nodiscard]] constexpr std::uint64_t shr_round(std::uint64_t mag, int shift) {
  if (shift <= 0) return mag;
  const std::uint64_t q = mag >> shift;
  return ((mag >> (shift - 1)) & 1U) != 0U ? q + 1U : q;
}

/// mag * 2^shift, or UINT64_MAX (which pack() saturates) when the product exceeds 2^63.
[[nodiscard]] constexpr std::uint64_t shl_sat(std::uint64_t mag, int shift) {
  if (shift <= 0 || mag == 0U) return mag;
  if (shift >= 64) return std::numeric_limits<std::uint64_t>::max();
  if (mag > ((std::uint64_t{1} << 63U) >> shift)) return std::numeric_limits<std::uint64_t>::max();
  return mag << shift;
}

/// Unsigned 128-bit value as two halves (portable: no __int128 on 32-bit targets).
struct U128 {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
};

[[nodiscard]] constexpr U128 mul_u64(std::uint64_t a, std::uint64_t b) {
  constexpr std::uint64_t kLow = 0xFFFFFFFFU;
  const std::uint64_t a0 = a & kLow;
  const std::uint64_t a1 = a >> 32U;
  const std::uint64_t b0 = b & kLow;
  const std::uint64_t b1 = b >> 32U;
  const std::uint64_t p00 = a0 * b0;
  const std::uint64_t p01 = a0 * b1;
  const std::uint64_t p10 = a1 * b0;
  const std::uint64_t p11 = a1 * b1;
  const std::uint64_t mid = (p00 >> 32U) + (p01 & kLow) + (p10 & kLow);  // < 3 * 2^32
  U128 r;
  r.lo = (p00 & kLow) | (mid << 32U);
  r.hi = p11 + (p01 >> 32U) + (p10 >> 32U) + (mid >> 32U);
  return r;
}

[[nodiscard]] constexpr bool bit_of(const U128& v, int i) {
  return i >= 64 ? ((v.hi >> (i - 64)) & 1U) != 0U : ((v.lo >> i) & 1U) != 0U;
}

[[nodiscard]] constexpr U128 shr(const U128& v, int shift) {
  if (shift <= 0) return v;
  if (shift >= 128) return U128{};
  if (shift >= 64) return U128{0U, v.hi >> (shift - 64)};
  return U128{v.hi >> shift, (v.lo >> shift) | (v.hi << (64 - shift))};
}

/// v / 2^shift rounded half up, narrowed to 64 bits (UINT64_MAX when it does not fit).
[[nodiscard]] constexpr std::uint64_t shr_round_narrow(const U128& v, int shift) {
  const U128 q = shr(v, shift);
  if (q.hi != 0U) return std::numeric_limits<std::uint64_t>::max();
  const bool round_up = shift > 0 && shift <= 128 && bit_of(v, shift - 1);
  if (!round_up) return q.lo;
  return q.lo == std::numeric_limits<std::uint64_t>::max() ? q.lo : q.lo + 1U;
}

/// round(n / d) half up for n < 2^127, d > 0, narrowed to 64 bits (UINT64_MAX when too big).
/// Shift-subtract long division: 128 steps, only used by 64-bit division.
[[nodiscard]] constexpr std::uint64_t div_round_narrow(const U128& n, std::uint64_t d) {
  U128 q;
  std::uint64_t r = 0;
  for (int i = 127; i >= 0; --i) {
    const bool carry = (r >> 63U) != 0U;
    r = (r << 1U) | (bit_of(n, i) ? 1U : 0U);
    q.hi = (q.hi << 1U) | (q.lo >> 63U);
    q.lo <<= 1U;
    if (carry || r >= d) {
      r -= d;  // modulo 2^64 this is exact: the true remainder is below d
      q.lo |= 1U;
    }
  }
  if (q.hi != 0U) return std::numeric_limits<std::uint64_t>::max();
  if (r >= d - r) {  // remainder >= d / 2: round the magnitude up
    return q.lo == std::numeric_limits<std::uint64_t>::max() ? q.lo : q.lo + 1U;
  }
  return q.lo;
}

}  // namespace detail

/// Signed Q format: Int is std::int32_t or std::int64_t, 0 <= FracBits < bits of Int.
template <typename Int, int FracBits>
struct Q {
  static_assert(std::is_same_v<Int, std::int32_t> || std::is_same_v<Int, std::int64_t>,
                "Q formats are stored in int32_t or int64_t");
  static constexpr int kBits = static_cast<int>(sizeof(Int)) * 8;
  static_assert(FracBits >= 0 && FracBits < kBits, "FracBits out of range");

  using raw_type = Int;
  static constexpr int kFracBits = FracBits;
  static constexpr int kIntBits = kBits - FracBits;  ///< integer bits including the sign

  Int raw = 0;

  [[nodiscard]] static constexpr Q from_raw(Int r) {
    Q q;
    q.raw = r;
    return q;
  }
  [[nodiscard]] static constexpr Q max() { return from_raw(std::numeric_limits<Int>::max()); }
  [[nodiscard]] static constexpr Q min() { return from_raw(std::numeric_limits<Int>::min()); }
  [[nodiscard]] static constexpr Q lsb() { return from_raw(1); }
  [[nodiscard]] static constexpr Q zero() { return from_raw(0); }

  /// Value of one LSB (2^-FracBits).
  [[nodiscard]] static constexpr double resolution() { return pow2(-FracBits); }
  [[nodiscard]] static constexpr double max_value() { return max().to_double(); }
  [[nodiscard]] static constexpr double min_value() { return min().to_double(); }

  /// Nearest representable value (ties away from zero), saturated and flagged outside the range.
  [[nodiscard]] static constexpr QResult<Q> from_double(double x) {
    return wrap(
        quantize(x, FracBits, std::numeric_limits<Int>::min(), std::numeric_limits<Int>::max()));
  }
  [[nodiscard]] static constexpr QResult<Q> from_float(float x) {
    return wrap(
        quantize(x, FracBits, std::numeric_limits<Int>::min(), std::numeric_limits<Int>::max()));
  }
  /// An integer value (v * 2^FracBits), saturated and flagged when it does not fit.
  [[nodiscard]] static constexpr QResult<Q> from_int(std::int64_t v) {
    QResult<Q> r;
    r.value.raw =
        detail::pack<Int>(v < 0, detail::shl_sat(detail::magnitude(v), FracBits), r.flags);
    return r;
  }

  /// Exact for 32-bit formats; 64-bit raw values with more than 53 significant bits round once.
  [[nodiscard]] constexpr double to_double() const {
    return static_cast<double>(raw) * pow2(-FracBits);
  }
  /// One rounding (to float's 24-bit significand), then an exact scaling.
  [[nodiscard]] constexpr float to_float() const {
    return static_cast<float>(raw) * static_cast<float>(pow2(-FracBits));
  }
  /// Nearest integer, ties away from zero (never overflows: |result| <= 2^(kIntBits-1)).
  [[nodiscard]] constexpr std::int64_t round_to_int() const {
    const std::uint64_t m = detail::shr_round(detail::magnitude(raw), FracBits);
    // negate in unsigned arithmetic: m == 2^63 (Q<int64_t, 0>::min()) maps to INT64_MIN
    return raw < 0 ? static_cast<std::int64_t>(~m + 1U) : static_cast<std::int64_t>(m);
  }

  friend constexpr bool operator==(const Q&, const Q&) = default;
  friend constexpr auto operator<=>(const Q&, const Q&) = default;

 private:
  static constexpr QResult<Q> wrap(const QResult<std::int64_t>& r) {
    QResult<Q> out;
    out.value.raw = static_cast<Int>(r.value);
    out.flags = r.flags;
    return out;
  }
};

template <typename T>
struct is_q : std::false_type {};
template <typename Int, int F>
struct is_q<Q<Int, F>> : std::true_type {};
template <typename T>
inline constexpr bool is_q_v = is_q<T>::value;

// Formats used across the project (see protocol/fixed_field.hpp for the bus fields).
using Q8_24 = Q<std::int32_t, 24>;   ///< position on the bus (rad or m)
using Q12_20 = Q<std::int32_t, 20>;  ///< velocity and effort on the bus
using Q16_16 = Q<std::int32_t, 16>;
using Q1_31 = Q<std::int32_t, 31>;   ///< [-1, 1): gains, normalised values
using Q32_32 = Q<std::int64_t, 32>;  ///< wide accumulators
using Q16_48 = Q<std::int64_t, 48>;  ///< fine accumulators (e.g. integrated position)

/// a + b, saturated.
template <typename Int, int F>
[[nodiscard]] constexpr QResult<Q<Int, F>> add(Q<Int, F> a, Q<Int, F> b) {
  QResult<Q<Int, F>> r;
  if constexpr (sizeof(Int) == 4) {
    const std::int64_t s = static_cast<std::int64_t>(a.raw) + static_cast<std::int64_t>(b.raw);
    r.value.raw = detail::pack<Int>(s < 0, detail::magnitude(s), r.flags);
  } else {
    Int s = 0;
    if (__builtin_add_overflow(a.raw, b.raw, &s)) {
      // both operands have the same sign when the sum overflows
      r.value = a.raw < 0 ? Q<Int, F>::min() : Q<Int, F>::max();
      r.flags = a.raw < 0 ? kQSatLow : kQSatHigh;
    } else {
      r.value.raw = s;
    }
  }
  return r;
}

/// a - b, saturated.
template <typename Int, int F>
[[nodiscard]] constexpr QResult<Q<Int, F>> sub(Q<Int, F> a, Q<Int, F> b) {
  QResult<Q<Int, F>> r;
  if constexpr (sizeof(Int) == 4) {
    const std::int64_t s = static_cast<std::int64_t>(a.raw) - static_cast<std::int64_t>(b.raw);
    r.value.raw = detail::pack<Int>(s < 0, detail::magnitude(s), r.flags);
  } else {
    Int s = 0;
    if (__builtin_sub_overflow(a.raw, b.raw, &s)) {
      // overflow only when the signs differ: the result has the sign of a
      r.value = a.raw < 0 ? Q<Int, F>::min() : Q<Int, F>::max();
      r.flags = a.raw < 0 ? kQSatLow : kQSatHigh;
    } else {
      r.value.raw = s;
    }
  }
  return r;
}

/// -a, saturated (only -min() saturates, to max()).
template <typename Int, int F>
[[nodiscard]] constexpr QResult<Q<Int, F>> neg(Q<Int, F> a) {
  QResult<Q<Int, F>> r;
  r.value.raw = detail::pack<Int>(a.raw > 0, detail::magnitude(a.raw), r.flags);
  return r;
}

/// |a|, saturated (only |min()| saturates, to max()).
template <typename Int, int F>
[[nodiscard]] constexpr QResult<Q<Int, F>> abs(Q<Int, F> a) {
  QResult<Q<Int, F>> r;
  r.value.raw = detail::pack<Int>(false, detail::magnitude(a.raw), r.flags);
  return r;
}

/// a * b in the same format, rounded to nearest (ties away from zero) and saturated.
template <typename Int, int F>
[[nodiscard]] constexpr QResult<Q<Int, F>> mul(Q<Int, F> a, Q<Int, F> b) {
  QResult<Q<Int, F>> r;
  const bool negative = (a.raw < 0) != (b.raw < 0);
  if constexpr (sizeof(Int) == 4) {
    // |a * b| <= 2^62: exact in 64 bits (one SMULL on a Cortex-M)
    const std::int64_t p = static_cast<std::int64_t>(a.raw) * static_cast<std::int64_t>(b.raw);
    r.value.raw = detail::pack<Int>(negative, detail::shr_round(detail::magnitude(p), F), r.flags);
  } else {
    const detail::U128 p =
        detail::mul_u64(detail::magnitude(a.raw), detail::magnitude(b.raw));  // <= 2^126
    r.value.raw = detail::pack<Int>(negative, detail::shr_round_narrow(p, F), r.flags);
  }
  return r;
}

/// a * b with operands and result in any formats (e.g. a Q1.31 gain times a Q12.20 error into a
/// Q16.16 command); the exact product is rounded once and saturated.
template <typename R, typename A, typename B>
[[nodiscard]] constexpr QResult<R> mul_to(A a, B b) {
  static_assert(is_q_v<R> && is_q_v<A> && is_q_v<B>);
  using RInt = typename R::raw_type;
  QResult<R> r;
  const bool negative = (a.raw < 0) != (b.raw < 0);
  const int shift = A::kFracBits + B::kFracBits - R::kFracBits;
  std::uint64_t mag = 0;
  if constexpr (sizeof(typename A::raw_type) == 4 && sizeof(typename B::raw_type) == 4) {
    // Two 32-bit operands: the exact product fits 64 bits (|a b| <= 2^62, one SMULL on a
    // Cortex-M), and shift <= 62; same result as the 128-bit path below, much cheaper on 32-bit
    // targets.
    const std::int64_t p64 = static_cast<std::int64_t>(a.raw) * static_cast<std::int64_t>(b.raw);
    const std::uint64_t m = detail::magnitude(p64);
    mag = shift >= 0 ? detail::shr_round(m, shift) : detail::shl_sat(m, -shift);
  } else {
    const detail::U128 p = detail::mul_u64(detail::magnitude(a.raw), detail::magnitude(b.raw));
    if (shift >= 0) {
      mag = detail::shr_round_narrow(p, shift);
    } else {
      mag = p.hi != 0U ? std::numeric_limits<std::uint64_t>::max() : detail::shl_sat(p.lo, -shift);
    }
  }
  r.value.raw = detail::pack<RInt>(negative, mag, r.flags);
  return r;
}

/// a / b in the same format, rounded to nearest (ties away from zero) and saturated. b == 0 gives
/// kQInvalid with max() for a > 0, min() for a < 0 and 0 for a == 0.
template <typename Int, int F>
[[nodiscard]] constexpr QResult<Q<Int, F>> div(Q<Int, F> a, Q<Int, F> b) {
  QResult<Q<Int, F>> r;
  if (b.raw == 0) {
    r.flags = kQInvalid;
    r.value = a.raw > 0 ? Q<Int, F>::max() : (a.raw < 0 ? Q<Int, F>::min() : Q<Int, F>::zero());
    return r;
  }
  const bool negative = (a.raw < 0) != (b.raw < 0);
  const std::uint64_t d = detail::magnitude(b.raw);
  std::uint64_t mag = 0;
  if constexpr (sizeof(Int) == 4) {
    const std::uint64_t n = detail::magnitude(a.raw) << F;  // <= 2^31 * 2^31
    const std::uint64_t q = n / d;
    const std::uint64_t rem = n % d;
    mag = rem >= d - rem ? q + 1U : q;
  } else {
    // |a| * 2^F <= 2^63 * 2^62 < 2^127
    mag = detail::div_round_narrow(detail::mul_u64(detail::magnitude(a.raw), std::uint64_t{1} << F),
                                   d);
  }
  r.value.raw = detail::pack<Int>(negative, mag, r.flags);
  return r;
}

/// Conversion between formats: rounds to nearest (ties away from zero) when fraction bits are
/// dropped, saturates and flags when the value does not fit.
template <typename To, typename From>
[[nodiscard]] constexpr QResult<To> q_cast(From v) {
  static_assert(is_q_v<To> && is_q_v<From>);
  QResult<To> r;
  const int shift = From::kFracBits - To::kFracBits;
  const std::uint64_t m = detail::magnitude(v.raw);
  const std::uint64_t mag = shift >= 0 ? detail::shr_round(m, shift) : detail::shl_sat(m, -shift);
  r.value.raw = detail::pack<typename To::raw_type>(v.raw < 0, mag, r.flags);
  return r;
}

/// Clamp to [lo, hi] (no flags: clamping is the intent). Precondition lo <= hi.
template <typename Int, int F>
[[nodiscard]] constexpr Q<Int, F> clamp(Q<Int, F> v, Q<Int, F> lo, Q<Int, F> hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}

}  // namespace math
