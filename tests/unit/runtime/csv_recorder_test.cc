#include "runtime/csv_recorder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>

namespace hcc::runtime {
namespace {

TEST(GlobMatch, StarsAndQuestionMarks) {
  EXPECT_TRUE(glob_match("M.*", "M.Base.FL.speed"));
  EXPECT_TRUE(glob_match("*.speed", "M.Base.FL.speed"));
  EXPECT_TRUE(glob_match("M.Base.?L.*", "M.Base.FL.speed"));
  EXPECT_FALSE(glob_match("M.Base.?R.*", "M.Base.FL.speed"));
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_FALSE(glob_match("a*b", "ac"));
}

TEST(CsvRecorder, HeaderRowsAndTheTwoRowsOfAPoint) {
  Model m;
  Variable a;
  a.path = "b.y";
  m.vars.push_back(a);
  Variable l;
  l.path = "b#1.k";
  l.local = true;  // locals are not recorded
  m.vars.push_back(l);
  Variable c;
  c.path = "c.z";
  m.vars.push_back(c);
  std::ostringstream csv, events;
  CsvRecorder rec(csv, &events, {"b.*"});
  rec.begin(m);
  m.vars[0].value = 1.0;
  rec.row(0.0, m, true);  // no left-limit row before the first instant
  rec.row(0.0, m, false);
  m.vars[0].value = -0.0;
  rec.row(0.5, m, false);
  rec.row(0.5, m, true);  // a point right at an output step: left limit, then new value
  m.vars[0].left = 0.0;
  m.vars[0].value = 2.5;
  rec.event(0.5, "root of line 3:4 ", {0}, m);
  rec.row(0.5, m, false);
  rec.end();
  EXPECT_EQ(csv.str(), "time,b.y\n0,1\n0.5,0\n0.5,0\n0.5,2.5\n");
  EXPECT_EQ(events.str(), "time,cause,changed\n0.5,\"root of line 3:4\",\"b.y: 0 -> 2.5\"\n");
}

TEST(CsvRecorder, ShortestRoundTripNumbersAndNoMinusZero) {
  Model m;
  Variable a;
  a.path = "x";
  m.vars.push_back(a);
  std::ostringstream csv, events;
  CsvRecorder rec(csv, &events, {});
  rec.begin(m);
  m.vars[0].value = 0.1;
  rec.row(0.0, m, false);
  m.vars[0].value = 1.0 / 3.0;
  rec.row(0.03, m, false);
  m.vars[0].value = -0.0;
  rec.row(1e-7, m, false);
  m.vars[0].value = 1e300;
  rec.row(2.0, m, false);
  EXPECT_EQ(csv.str(), "time,x\n0,0.1\n0.03,0.3333333333333333\n1e-07,0\n2,1e+300\n");
  // The events log: -0 printed as 0; a value that only differs in the last bit shows it;
  // a listed variable whose value is unchanged (or NaN both sides) is not a change.
  Variable b;
  b.path = "y";
  m.vars.push_back(b);
  Variable c;
  c.path = "z";
  m.vars.push_back(c);
  m.vars[0].left = 0.1122189109;
  m.vars[0].value = std::nextafter(0.1122189109, 1.0);
  m.vars[1].left = 2.0;
  m.vars[1].value = -0.0;
  m.vars[2].left = m.vars[2].value = 5.0;
  rec.event(1.0, "wait", {0, 1, 2}, m);
  m.vars[0].left = std::nan("");
  m.vars[0].value = std::nan("");
  rec.event(2.0, "wait", {0}, m);
  EXPECT_EQ(events.str(),
            "time,cause,changed\n"
            "1,\"wait\",\"x: 0.1122189109 -> 0.11221891090000001; y: 2 -> 0\"\n"
            "2,\"wait\",\"\"\n");
}

std::string fmt_bits(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%a", v);
  return b;
}

// printf's %.*g with the fewest significant digits that read back as `v` (an independent
// candidate for the shortest form; the recorder's must not be longer).
std::string shortest_printf(double v) {
  char b[64];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(b, sizeof b, "%.*g", p, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

// Every finite double reads back (strtod) as exactly itself, bit for bit, and is written
// in no more characters than the shortest %g form that does.
void expect_round_trip(double v) {
  std::string s;
  append_number(s, v);
  char* end = nullptr;
  double back = std::strtod(s.c_str(), &end);
  ASSERT_EQ(end, s.c_str() + s.size()) << s;
  double want = v == 0.0 ? 0.0 : v;  // -0 is written as 0
  std::uint64_t a, b;
  std::memcpy(&a, &back, sizeof a);
  std::memcpy(&b, &want, sizeof b);
  EXPECT_EQ(a, b) << "wrote " << s << " for " << fmt_bits(v);
  EXPECT_LE(s.size(), shortest_printf(want).size()) << s << " for " << fmt_bits(v);
}

TEST(AppendNumber, RandomBitPatternsReadBackExactly) {
  std::mt19937_64 rng(20261215);
  int finite = 0;
  for (int i = 0; i < 40000; ++i) {
    std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    ++finite;
    expect_round_trip(v);
    if (HasFailure()) return;
  }
  EXPECT_GT(finite, 38000);
}

TEST(AppendNumber, RandomValuesOfTypicalSizeReadBackExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1000.0, 1000.0);
  for (int i = 0; i < 20000; ++i) {
    expect_round_trip(u(rng));
    if (HasFailure()) return;
  }
}

TEST(AppendNumber, ExtremesSubnormalsIntegersAndSpecials) {
  using L = std::numeric_limits<double>;
  for (double v : {0.0,
                   1.0,
                   -1.0,
                   0.1,
                   0.03,
                   1.0 / 3.0,
                   2.0 / 3.0,
                   L::max(),
                   -L::max(),
                   L::min(),
                   -L::min(),
                   L::denorm_min(),
                   -L::denorm_min(),
                   L::min() / 3.0,
                   L::epsilon(),
                   1e-300,
                   1e300,
                   1e22,
                   1e23,
                   9007199254740992.0,
                   9007199254740993.0,
                   4503599627370495.5,
                   123456789012345680.0,
                   5e-324,
                   2.2250738585072009e-308,
                   std::nextafter(1.0, 2.0),
                   std::nextafter(1.0, 0.0)}) {
    expect_round_trip(v);
  }
  for (long long k = -100000; k <= 100000; k += 7) expect_round_trip(static_cast<double>(k));
  for (int e = -1074; e <= 1023; ++e) expect_round_trip(std::ldexp(1.0, e));
  // Known forms: integers without a point, the shorter of fixed and exponent notation.
  auto str = [](double v) {
    std::string s;
    append_number(s, v);
    return s;
  };
  EXPECT_EQ(str(15.0), "15");
  EXPECT_EQ(str(-0.0), "0");
  EXPECT_EQ(str(0.03), "0.03");
  EXPECT_EQ(str(1e-7), "1e-07");
  EXPECT_EQ(str(5e-324), "5e-324");
  EXPECT_EQ(str(1.5e300), "1.5e+300");
  EXPECT_EQ(str(L::infinity()), "inf");
  EXPECT_EQ(str(-L::infinity()), "-inf");
  EXPECT_EQ(str(L::quiet_NaN()), "nan");
  EXPECT_EQ(str(-L::quiet_NaN()), "nan");
}

}  // namespace
}  // namespace hcc::runtime
