// Numbers as text without printf (hal_linux/number_text.hpp).
#include "hal_linux/number_text.hpp"

#include <charconv>

namespace hal_linux {

namespace {

std::size_t terminate(char* buf, std::size_t size, std::to_chars_result r) {
  if (r.ec != std::errc{}) {
    if (size > 0) buf[0] = '\0';
    return 0;
  }
  const auto n = static_cast<std::size_t>(r.ptr - buf);
  if (n < size) buf[n] = '\0';
  return n;
}

}  // namespace

std::size_t format_g(char* buf, std::size_t size, double v, int precision) {
  return terminate(buf, size,
                   std::to_chars(buf, buf + size, v, std::chars_format::general, precision));
}

std::size_t format_i64(char* buf, std::size_t size, std::int64_t v) {
  return terminate(buf, size, std::to_chars(buf, buf + size, v));
}

std::size_t format_u64(char* buf, std::size_t size, std::uint64_t v) {
  return terminate(buf, size, std::to_chars(buf, buf + size, v));
}

}  // namespace hal_linux
