#include "runtime/csv_recorder.h"

#include <gtest/gtest.h>

#include <cmath>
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

}  // namespace
}  // namespace hcc::runtime
