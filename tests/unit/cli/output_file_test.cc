#include "cli/output_file.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <string>

namespace hcc::cli {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "hcc-output-file-XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(OutputFileTest, OpensWithoutTruncatingUntilAsked) {
  fs::path p = dir_ / "a.csv";
  std::ofstream(p) << "old content\n";
  OutputFile f;
  std::string error;
  ASSERT_TRUE(f.open(p.string(), error)) << error;
  EXPECT_TRUE(f.regular());
  EXPECT_EQ(slurp(p), "old content\n");
  ASSERT_TRUE(f.truncate(error));
  std::ostream os(&f);
  os << "time,x\n0,1\n";
  EXPECT_TRUE(f.flush_out());
  EXPECT_EQ(slurp(p), "time,x\n0,1\n");
  f.remove_if_created();  // it existed before: kept
  EXPECT_TRUE(fs::exists(p));
}

TEST_F(OutputFileTest, RemovesAFileItCreated) {
  fs::path p = dir_ / "new.csv";
  OutputFile f;
  std::string error;
  ASSERT_TRUE(f.open(p.string(), error));
  EXPECT_TRUE(fs::exists(p));
  f.remove_if_created();
  EXPECT_FALSE(fs::exists(p));
}

TEST_F(OutputFileTest, SaysWhyItCannotOpen) {
  OutputFile f;
  std::string error;
  EXPECT_FALSE(f.open((dir_ / "no" / "such.csv").string(), error));
  EXPECT_EQ(error, "cannot write '" + (dir_ / "no" / "such.csv").string() +
                       "': No such file or directory");
}

TEST_F(OutputFileTest, AWriteFailureKeepsItsErrno) {
  OutputFile f;
  std::string error;
  ASSERT_TRUE(f.open("/dev/full", error)) << error;
  std::ostream os(&f);
  os << "0,1\n";
  EXPECT_FALSE(f.flush_out());
  EXPECT_TRUE(f.failed());
  EXPECT_EQ(f.error(), "cannot write '/dev/full': No space left on device");
  os << "1,2\n";  // later writes fail at once
  EXPECT_TRUE(os.fail());
}

// A file size limit makes write() stop part-way (as a full disk does): the file is cut
// back to its last whole line.
TEST_F(OutputFileTest, APartialWriteLeavesWholeLines) {
  fs::path p = dir_ / "big.csv";
  std::string rows;
  for (int i = 0; i < 200; ++i) rows += std::to_string(i) + ",0.123456789\n";  // ~ 3 KB
  ASSERT_GT(rows.size(), 1000u);
  auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  rlimit small = old_limit;
  small.rlim_cur = 1000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  bool ok;
  std::string error, message;
  {
    OutputFile f;
    ASSERT_TRUE(f.open(p.string(), error));
    std::ostream os(&f);
    os.write(rows.data(), static_cast<std::streamsize>(rows.size()));
    ok = f.flush_out();
    message = f.error();
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_FALSE(ok);
  EXPECT_EQ(message, "cannot write '" + p.string() + "': File too large");
  std::string kept = slurp(p);
  ASSERT_FALSE(kept.empty());
  EXPECT_LE(kept.size(), 1000u);
  EXPECT_EQ(kept.back(), '\n');
  EXPECT_EQ(rows.compare(0, kept.size(), kept), 0);  // a prefix of whole lines
  EXPECT_EQ(rows[kept.size() - 1], '\n');
}

}  // namespace
}  // namespace hcc::cli
