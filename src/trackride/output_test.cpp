// The output stage's number format: append_g10 writes what printf's "%.10g"
// writes, character for character, so that the time series and the tables
// read as before it replaced printf.
#include "trackride/output.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

namespace trackride {
namespace {

std::string printf_g10(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

TEST(Output, NumbersAreWrittenAsPrintfsG10) {
  // Values where %g changes form or rounds up a digit, and the extremes.
  const double edges[] = {0.0, -0.0, 1.0, -1.0, 1e-5, 1e-4, 9.9999999995e-5, 0.0001, 1e10, 9999999999.0,
                          9999999999.5, 1e9, 123456789012.0, 0.1, 1.0 / 3.0, 2.0 / 3.0, 5e-324, DBL_MIN,
                          DBL_MAX, -DBL_MAX, 1.00000000005, 1.00000000015, 0.30000000000000004, 7.2e-17};
  for (double v : edges) {
    std::string text;
    append_g10(text, v);
    EXPECT_EQ(text, printf_g10(v)) << v;
  }
  // Every kind of double: random bit patterns (all exponents), and numbers
  // of the time series' sizes.
  std::mt19937_64 random(20261220);
  std::uniform_real_distribution<double> size(-12.0, 12.0);
  for (int k = 0; k < 200000; ++k) {
    double v;
    if (k % 2 == 0) {
      const std::uint64_t bits = random();
      std::memcpy(&v, &bits, sizeof v);
      if (!std::isfinite(v)) continue;
    } else {
      v = (random() % 2 ? 1.0 : -1.0) * std::pow(10.0, size(random));
    }
    std::string text = "x";
    append_g10(text, v);
    ASSERT_EQ(text, "x" + printf_g10(v)) << v;
  }
}

}  // namespace
}  // namespace trackride
