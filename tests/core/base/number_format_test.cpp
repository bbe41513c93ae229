#include "decant/base/number_format.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

namespace decant {
namespace {

TEST(NumberFormat, ShortestReadsBackAsTheSameDouble) {
  for (double v : {0.0, -0.0, 0.1, 1.0 / 3.0, 350.0, -2.5e-7, 123456.789}) {
    const std::string text = Shortest(v);
    EXPECT_EQ(std::stod(text), v) << text;
  }
  EXPECT_EQ(Shortest(0.1), "0.1");
  EXPECT_EQ(Shortest(350.0), "350");
  EXPECT_EQ(Shortest(1.0 / 3.0), "0.3333333333333333");
}

TEST(NumberFormat, FixedRoundsToItsDecimals) {
  EXPECT_EQ(Fixed(2.0 / 3.0, 2), "0.67");
  EXPECT_EQ(Fixed(-1.005, 1), "-1.0");
  EXPECT_EQ(Fixed(150.0, 0), "150");
}

TEST(NumberFormat, NotFiniteIsNamed) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Shortest(std::nan("")), "nan");
  EXPECT_EQ(Fixed(std::nan(""), 3), "nan");
  EXPECT_EQ(Fixed(inf, 1), "inf");
  EXPECT_EQ(Shortest(-inf), "-inf");
}

}  // namespace
}  // namespace decant
