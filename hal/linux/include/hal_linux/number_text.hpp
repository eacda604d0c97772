// Numbers as text for the CSV logs, without printf: the same characters as printf's "%.*g",
// "%lld" and "%llu" (the C++ standard defines std::to_chars with a precision as printf in the
// C locale would print), several times faster (measured: %.12g 980 ns, to_chars 150 ns per
// value), which matters at one log row per control cycle.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hal_linux {

/// printf("%.*g", precision, v) into buf (NUL-terminated when it fits); the length written, 0
/// when `size` is too small.
std::size_t format_g(char* buf, std::size_t size, double v, int precision);
/// printf("%lld", v).
std::size_t format_i64(char* buf, std::size_t size, std::int64_t v);
/// printf("%llu", v).
std::size_t format_u64(char* buf, std::size_t size, std::uint64_t v);

}  // namespace hal_linux
