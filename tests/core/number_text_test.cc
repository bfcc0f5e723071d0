#include "core/number_text.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace occloop {
namespace {

TEST(NumberText, ShortestDecimalReadsBackExactly) {
  EXPECT_EQ(ShortestDecimal(1.5), "1.5");
  EXPECT_EQ(ShortestDecimal(0.1), "0.1");
  EXPECT_EQ(ShortestDecimal(-2.0), "-2");
  EXPECT_EQ(ShortestDecimal(10.0), "10");
  EXPECT_EQ(ShortestDecimal(35.0), "35");
  for (const double v : {1.0 / 3.0, 2.0 / 3.0, 1e-300, 123456789.123, -0.000125}) {
    EXPECT_EQ(std::strtod(ShortestDecimal(v).c_str(), nullptr), v) << ShortestDecimal(v);
  }
  EXPECT_THROW(ShortestDecimal(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(ShortestDecimal(std::numeric_limits<double>::infinity()), std::invalid_argument);
}

TEST(NumberText, ParseFiniteNumberTakesOnlyAWholeFiniteNumber) {
  EXPECT_EQ(*ParseFiniteNumber("1.5"), 1.5);
  EXPECT_EQ(*ParseFiniteNumber("-2"), -2.0);
  EXPECT_EQ(*ParseFiniteNumber("1e-3"), 1e-3);
  for (const char* bad : {"", "1x", "x", "nan", "inf", "-inf", "1.5 ", " ", "1e999"}) {
    EXPECT_FALSE(ParseFiniteNumber(bad).has_value()) << "'" << bad << "'";
  }
}

}  // namespace
}  // namespace occloop
