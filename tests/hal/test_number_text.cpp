// format_g / format_i64 / format_u64 print exactly what printf prints: the CSV logs (and so the
// runs' log_sha256) do not depend on which of the two wrote them.
#include <gtest/gtest.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "hal_linux/number_text.hpp"

namespace {

std::vector<double> values() {
  std::vector<double> v = {0.0,
                           -0.0,
                           1.0,
                           -1.0,
                           0.1,
                           1e15,
                           1e16,
                           123456789012.5,
                           999999999.5,
                           9.9999999995,
                           5e-324,
                           2.2250738585072014e-308,
                           std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN(),
                           -std::numeric_limits<double>::quiet_NaN()};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> exp10(-40, 40);
  std::uniform_int_distribution<std::uint64_t> bits;
  for (int i = 0; i < 200'000; ++i) {
    v.push_back(mant(rng) * std::pow(10.0, exp10(rng)));
    v.push_back(std::nearbyint(mant(rng) * 1e6));  // whole numbers of a log row
    double b = 0.0;
    const std::uint64_t raw = bits(rng);
    std::memcpy(&b, &raw, sizeof b);  // any bit pattern, subnormals and NaNs included
    v.push_back(b);
  }
  return v;
}

TEST(NumberText, FormatGIsPrintfG) {
  const std::vector<double> vs = values();
  for (const int precision : {6, 9, 12, 17}) {
    int differ = 0;
    for (const double v : vs) {
      char want[64];
      char got[64];
      const int n = std::snprintf(want, sizeof want, "%.*g", precision, v);
      const std::size_t m = hal_linux::format_g(got, sizeof got, v, precision);
      if (static_cast<std::size_t>(n) != m || std::strcmp(want, got) != 0) {
        if (++differ <= 5) ADD_FAILURE() << "%." << precision << "g: " << want << " vs " << got;
      }
    }
    EXPECT_EQ(differ, 0) << "precision " << precision;
  }
}

TEST(NumberText, IntegersArePrintfIntegers) {
  std::mt19937_64 rng(7);
  std::vector<std::int64_t> is = {0, 1, -1, std::numeric_limits<std::int64_t>::min(),
                                  std::numeric_limits<std::int64_t>::max()};
  for (int i = 0; i < 10'000; ++i) is.push_back(static_cast<std::int64_t>(rng()));
  for (const std::int64_t v : is) {
    char want[32];
    char got[32];
    std::snprintf(want, sizeof want, "%" PRId64, v);
    ASSERT_GT(hal_linux::format_i64(got, sizeof got, v), 0U);
    EXPECT_STREQ(want, got);
    std::snprintf(want, sizeof want, "%" PRIu64, static_cast<std::uint64_t>(v));
    ASSERT_GT(hal_linux::format_u64(got, sizeof got, static_cast<std::uint64_t>(v)), 0U);
    EXPECT_STREQ(want, got);
  }
}

TEST(NumberText, TooSmallABufferWritesNothing) {
  char buf[4] = {'x', 'x', 'x', 'x'};
  EXPECT_EQ(hal_linux::format_g(buf, sizeof buf, 3.14159, 9), 0U);
  EXPECT_EQ(buf[0], '\0');
  EXPECT_EQ(hal_linux::format_i64(buf, sizeof buf, 123), 3U);
  EXPECT_STREQ(buf, "123");
}

}  // namespace
