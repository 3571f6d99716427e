#include "runtime/csv_recorder.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace hcc::runtime
