// The front end's limits on hostile input: nesting, import chains, long names, file sizes
// and special files. Big inputs are built in memory here rather than committed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "lang/ast.h"
#include "lang/checker.h"
#include "lang/parser.h"
#include "test_util.h"

namespace hcc::lang {
namespace {

using testing::check_text;

bool any_error_contains(const testing::Checked& c, const std::string& text) {
  auto errors = c.errors();
  return std::any_of(errors.begin(), errors.end(),
                     [&](const std::string& e) { return e.find(text) != std::string::npos; });
}

std::string repeat(const std::string& s, size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (size_t i = 0; i < n; ++i) out += s;
  return out;
}

// ------------------------------------------------------------------ declaration order

TEST(Limits, ObjectBeforeItsClassIsCheckedLikeAfter) {
  const std::string cls = "class D { method go(s) { } function f(a) = a; }\n";
  const std::string use = "D d; d.go(); var x; always x = d.f();\n";
  auto before = check_text(use + cls);
  auto after = check_text(cls + use);
  std::vector<std::string> want = {"missing argument 's' for method 'go' (it has no default)",
                                   "missing argument 'a' for function 'f' (it has no default)"};
  EXPECT_EQ(after.errors(), want);
  EXPECT_EQ(before.errors(), want);
}

// ------------------------------------------------------------------ nesting

TEST(Limits, SeventyThousandNestedAlwaysAreRefusedWhileParsing) {
  auto c = check_text("var x;\n" + repeat("always ", 70000) + "x = 1;\n");
  EXPECT_TRUE(any_error_contains(c, "nesting too deep: more than 1000 levels"));
  EXPECT_EQ(c.errors().size(), 1u);
}

TEST(Limits, AMillionPrefixAndRightAssociativeOperatorsAreRefused) {
  for (const std::string& op : {std::string("-"), std::string("+"), std::string("!"),
                                std::string("2 ^ "), std::string("true ? 1 : ")}) {
    auto c = check_text("var x;\nalways x = " + repeat(op, 1000000) + "1;\n");
    EXPECT_TRUE(any_error_contains(c, "nesting too deep: more than 1000 levels")) << op;
    EXPECT_EQ(c.errors().size(), 1u) << op;
  }
}

TEST(Limits, AMillionLeftAssociativeTermsAreRefused) {
  auto c = check_text("var x;\nalways x = " + repeat("1 + ", 1000000) + "1;\n");
  EXPECT_TRUE(any_error_contains(c, "nesting too deep: more than 1000 levels"));
}

TEST(Limits, ParserStackLimitAcceptsTreesWithinTheDepthLimit) {
  // 900 nested foralls (7 parser symbols each) and a 990-term sum are within
  // kMaxTreeDepth: the earlier stack check must not refuse them.
  std::string text = "var x[2];\n";
  for (int i = 0; i < 900; ++i) text += "forall i" + std::to_string(i) + " in 0..1 do ";
  text += "x[i0] = 1;\n";
  auto c = check_text(text);
  EXPECT_TRUE(c.errors().empty()) << c.rendered().substr(0, 400);
  auto s = check_text("var y;\nalways y = " + repeat("1 + ", 990) + "1;\n");
  EXPECT_TRUE(s.errors().empty()) << s.rendered().substr(0, 400);
  auto p = check_text("var y;\nalways y = " + repeat("-", 990) + "1;\n");
  EXPECT_TRUE(p.errors().empty()) << p.rendered().substr(0, 400);
}

TEST(Limits, ChainOfFunctionsIsBoundedInTheChecker) {
  // f0 calls f1 calls f2 ...: typing a call types the callee in place.
  std::string text;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    text += "function f" + std::to_string(i) + "(a) = f" + std::to_string(i + 1) + "(a);\n";
  }
  text += "function f" + std::to_string(n) + "(a) = a;\nvar x;\nalways x = f0(1);\n";
  auto c = check_text(text);
  EXPECT_TRUE(any_error_contains(c, "functions call each other too deeply: 'f200' is the 201th"));
}

TEST(Limits, DeepBodiesOfChainedFunctionsAreBoundedInTheChecker) {
  // Each body is 900 levels deep (within the parser's cap); the chain adds them up.
  std::string text;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    text += "function f" + std::to_string(i) + "(a) = " + repeat("-", 900) + "f" +
            std::to_string(i + 1) + "(a);\n";
  }
  text += "function f" + std::to_string(n) + "(a) = a;\nvar x;\nalways x = f0(1);\n";
  auto c = check_text(text);
  EXPECT_TRUE(any_error_contains(c, "nesting too deep: more than 3000 levels of expressions"));
}

TEST(Limits, LongInheritanceChainsAreCheckedInLinearTimeAndCapped) {
  // C0 extends C1 extends ... C100000: each class is visited once; the chain is cut every
  // kMaxInheritanceDepth classes, with an error.
  std::string text;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    text += "class C" + std::to_string(i) + " extends C" + std::to_string(i + 1) + " { }\n";
  }
  text += "class C" + std::to_string(n) + " { var x; }\nC0 c;\n";
  auto c = check_text(text);
  EXPECT_TRUE(any_error_contains(c, "inheritance chain too deep: 'C"));
  // Within the cap a chain is fine, and members are found through it.
  std::string ok;
  for (int i = 0; i < 200; ++i) {
    ok += "class D" + std::to_string(i) + " extends D" + std::to_string(i + 1) + " { }\n";
  }
  ok += "class D200 { var x; always x = 1; }\nD0 d;\nvar y;\nalways y = d.x;\n";
  auto fine = check_text(ok);
  EXPECT_TRUE(fine.errors().empty()) << fine.rendered().substr(0, 400);
}

TEST(Limits, CallsWithManyArgumentsAreCheckedInLinearTime) {
  // 50,000 parameters, given positionally and by name: matching them must not compare
  // every argument with every parameter (2.5e9 string comparisons).
  const int n = 50000;
  std::string params, positional, named;
  for (int i = 0; i < n; ++i) {
    std::string p = "p" + std::to_string(i);
    params += (i ? ", " : "") + p;
    positional += std::string(i ? ", " : "") + "1";
    named += (i ? ", " : "") + p + " = 1";
  }
  std::string text = "function f(" + params + ") = p0;\nvar x, y;\nalways x = f(" + positional +
                     ");\nalways y = f(" + named + ");\n";
  // (Tests assert no wall time; the binder looks names up in a hash map made once per
  // call, lang/arguments.cc, and this case runs in well under a second.)
  auto c = check_text(text);
  EXPECT_TRUE(c.errors().empty()) << c.rendered().substr(0, 400);
}

TEST(Limits, DeepTreesAreFreedWithoutRecursion) {
  // Far deeper than the parser allows: only an iterative destructor survives this.
  {
    auto root = std::make_unique<Expr>(ExprKind::kUnary, SourceRange{});
    Expr* e = root.get();
    for (int i = 0; i < 2000000; ++i) {
      e->a = std::make_unique<Expr>(i % 2 ? ExprKind::kUnary : ExprKind::kCall, SourceRange{});
      if (e->kind == ExprKind::kCall) {
        e->args.push_back({"", {}, std::make_unique<Expr>(ExprKind::kNumber, SourceRange{})});
      }
      e = e->a.get();
    }
  }
  {
    auto root = std::make_unique<Node>(NodeKind::kAlways, SourceRange{});
    Node* n = root.get();
    for (int i = 0; i < 2000000; ++i) {
      auto child =
          std::make_unique<Node>(i % 2 ? NodeKind::kAlways : NodeKind::kBlock, SourceRange{});
      Node* next = child.get();
      if (n->kind == NodeKind::kBlock) {
        n->items.push_back(std::move(child));
      } else {
        n->body = std::move(child);
      }
      n = next;
    }
  }
  SUCCEED();
}

TEST(Limits, ImportChainsAreBounded) {
  MemoryFileSource fs;
  const int n = 12000;
  for (int i = 1; i < n; ++i) {
    fs.add("f" + std::to_string(i) + ".hcc", "import \"f" + std::to_string(i + 1) + ".hcc\";\n");
  }
  fs.add("f" + std::to_string(n) + ".hcc", "var x;\nalways x = 1;\n");
  SourceManager sources;
  Diagnostics diags(sources);
  Compilation comp;
  load_program_text("f0.hcc", "import \"f1.hcc\";\n", fs, {}, sources, diags, comp);
  ASSERT_EQ(diags.error_count(), 1);
  EXPECT_NE(diags.all().front().message.find("imports nested too deeply: more than 256 files"),
            std::string::npos);
  EXPECT_LE(sources.file_count(), kMaxImportDepth + 1);
}

// ------------------------------------------------------------------ "did you mean"

TEST(Limits, SuggestionsForHugeNamesAreBoundedAndEmpty) {
  std::vector<std::string> names = {"alpha", "beta", std::string(30000, 'a')};
  // (A full edit-distance matrix here would need 25e12 cells: bad_alloc, not a slow pass.)
  EXPECT_EQ(closest_name(std::string(30000, 'a') + "b", names), "");
  EXPECT_EQ(closest_name(std::string(5000000, 'a'), names), "");
  EXPECT_EQ(closest_name("alpah", {std::string(5000000, 'x'), "alpha"}), "alpha");
}

TEST(Limits, SuggestionsStillFindTheClosestName) {
  // Optimal string alignment distances, by hand: trun -> turn is one swap; velocty ->
  // velocity one insertion; vlcty is 3 edits from velocity, over the limit of 5 / 3 = 1.
  EXPECT_EQ(closest_name("trun", {"tree", "turn", "burn"}), "turn");
  EXPECT_EQ(closest_name("velocty", {"velocity", "position"}), "velocity");
  EXPECT_EQ(closest_name("vlcty", {"velocity"}), "");
  EXPECT_EQ(closest_name("Speed", {"speed", "spied"}), "speed");
}

TEST(Limits, UnknownThirtyKilobyteNameGetsAPlainError) {
  auto c = check_text("var x;\nalways x = " + std::string(30000, 'q') + ";\n");
  ASSERT_EQ(c.errors().size(), 1u);
  EXPECT_EQ(c.errors()[0].rfind("unknown name 'qqq", 0), 0u);
  EXPECT_EQ(c.errors()[0].find("did you mean"), std::string::npos);
}

// ------------------------------------------------------------------ files

class DiskFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("hcc_limits_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::permissions(dir_ / "locked.hcc", std::filesystem::perms::owner_all, ec);
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) {
    auto p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::filesystem::path dir_;
  DiskFileSource disk_;
};

TEST_F(DiskFiles, ReadsARegularFile) {
  auto r = disk_.read(write("m.hcc", "var x;\n"), kMaxFileBytes);
  ASSERT_EQ(r.status, ReadResult::Status::kOk);
  EXPECT_EQ(r.text, "var x;\n");
}

TEST_F(DiskFiles, SizeIsCheckedBeforeReading) {
  // A sparse file of 1 GiB: refused from its size alone (reading it would take seconds and
  // a gigabyte of memory).
  auto p = write("big.hcc", "");
  ASSERT_EQ(::truncate(p.c_str(), off_t{1} << 30), 0);
  auto r = disk_.read(p, kMaxFileBytes);
  EXPECT_EQ(r.status, ReadResult::Status::kTooLarge);
  EXPECT_EQ(r.size, uint64_t{1} << 30);
  EXPECT_TRUE(r.text.empty());
}

TEST_F(DiskFiles, MissingFolderFifoAndDeviceHaveTheirOwnMessages) {
  auto missing = disk_.read((dir_ / "none.hcc").string(), kMaxFileBytes);
  EXPECT_EQ(missing.status, ReadResult::Status::kNotFound);
  EXPECT_EQ(missing.error, "no such file");

  auto folder = disk_.read(dir_.string(), kMaxFileBytes);
  EXPECT_EQ(folder.status, ReadResult::Status::kError);
  EXPECT_EQ(folder.error, "is a directory, not a model file");

  auto fifo = (dir_ / "pipe.hcc").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto f = disk_.read(fifo, kMaxFileBytes);  // must not wait for a writer
  EXPECT_EQ(f.status, ReadResult::Status::kError);
  EXPECT_NE(f.error.find("is a pipe (FIFO)"), std::string::npos);
  EXPECT_TRUE(disk_.exists(fifo));

  auto dev = disk_.read("/dev/zero", kMaxFileBytes);
  EXPECT_EQ(dev.status, ReadResult::Status::kError);
  EXPECT_EQ(dev.error, "is a device, not a regular file");
}

TEST_F(DiskFiles, UnreadableProcFileIsAnErrorNotAnEmptyModel) {
  auto r = disk_.read("/proc/self/mem", kMaxFileBytes);
  EXPECT_EQ(r.status, ReadResult::Status::kError);
  EXPECT_EQ(r.error.rfind("read error: ", 0), 0u) << r.error;
}

TEST_F(DiskFiles, PermissionDeniedIsNotNoSuchFile) {
  auto p = write("locked.hcc", "var x;\n");
  std::filesystem::permissions(p, std::filesystem::perms::none);
  if (::geteuid() != 0) {
    auto r = disk_.read(p, kMaxFileBytes);
    EXPECT_EQ(r.status, ReadResult::Status::kError);
    EXPECT_EQ(r.error, "permission denied");
    return;
  }
  // Root reads files whatever their mode: read as the unprivileged user `nobody` (65534)
  // in a child process.
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
    auto r = DiskFileSource().read(p, kMaxFileBytes);
    ::_exit(r.status == ReadResult::Status::kError && r.error == "permission denied" ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 2) GTEST_SKIP() << "cannot switch to user nobody here";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the read did not fail with 'permission denied'";
}

TEST_F(DiskFiles, ImportOfAFolderSaysSo) {
  std::filesystem::create_directories(dir_ / "lib.hcc");
  auto main = write("main.hcc", "import \"lib.hcc\";\n");
  SourceManager sources;
  Diagnostics diags(sources);
  Compilation comp;
  ASSERT_TRUE(load_program(main, disk_, {}, sources, diags, comp));
  ASSERT_EQ(diags.error_count(), 1);
  const std::string& m = diags.all().front().message;
  EXPECT_NE(m.find("cannot read imported file"), std::string::npos) << m;
  EXPECT_NE(m.find("is a directory"), std::string::npos) << m;
}

TEST_F(DiskFiles, MainFileThatCannotBeReadGivesTheReason) {
  SourceManager sources;
  Diagnostics diags(sources);
  Compilation comp;
  std::string why;
  EXPECT_FALSE(load_program(dir_.string(), disk_, {}, sources, diags, comp, &why));
  EXPECT_EQ(why, "is a directory, not a model file");
}

TEST(Limits, PipeIsReadWithTheSizeLimit) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string text = "var x;\nalways x = 1;\n";
  ASSERT_EQ(::write(fds[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(fds[1]);
  auto r = read_descriptor(fds[0], kMaxFileBytes);
  ::close(fds[0]);
  ASSERT_EQ(r.status, ReadResult::Status::kOk);
  EXPECT_EQ(r.text, text);

  ASSERT_EQ(::pipe(fds), 0);
  ASSERT_EQ(::write(fds[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(fds[1]);
  auto small = read_descriptor(fds[0], 10);  // the text has 21 bytes
  ::close(fds[0]);
  EXPECT_EQ(small.status, ReadResult::Status::kTooLarge);
}

TEST(Limits, TooLargeImportIsAnErrorAtItsName) {
  MemoryFileSource fs;
  fs.add("big.hcc", std::string(100, ' '));
  SourceManager sources;
  Diagnostics diags(sources);
  Compilation comp;
  LoadOptions options;
  options.max_file_bytes = 50;
  load_program_text("main.hcc", "import \"big.hcc\";\n", fs, options, sources, diags, comp);
  ASSERT_EQ(diags.error_count(), 1);
  EXPECT_EQ(diags.all().front().message, "file too large (100 bytes; the limit is 50)");
}

TEST(Limits, ByteOrderMarkIsSkipped) {
  auto c = check_text("\xEF\xBB\xBFvar x;\nalways x = 1;\n");
  EXPECT_TRUE(c.errors().empty()) << c.rendered();
  // Columns count from after the mark.
  auto e = check_text("\xEF\xBB\xBFvar x;\nalways x = y;\n");
  ASSERT_EQ(e.diags->all().size(), 1u);
  EXPECT_EQ(e.diags->all().front().range.begin.line, 2);
  EXPECT_EQ(e.diags->all().front().range.begin.column, 12);
  // Only at the start of the file: elsewhere it is an invalid character.
  auto mid = check_text("var x;\xEF\xBB\xBF\nalways x = 1;\n");
  EXPECT_FALSE(mid.errors().empty());
}

}  // namespace
}  // namespace hcc::lang
