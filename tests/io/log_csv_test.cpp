// SPDX-License-Identifier: MIT
#include "pneutune/io/log_csv.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

std::filesystem::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::filesystem::path(::testing::TempDir()) /
         ("log_csv_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
}

// A file in the test's own scratch directory (ctest runs tests in parallel); removed afterwards.
std::string TempPath(const std::string& name) {
  std::filesystem::create_directories(TestDir());
  return (TestDir() / name).string();
}

class LogCsv : public ::testing::Test {
 protected:
  void TearDown() override { std::filesystem::remove_all(TestDir()); }
};

std::string WriteTemp(const std::string& content, const std::string& name = "log.csv") {
  const std::string path = TempPath(name);
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

// The InputError message ReadLogCsv throws for `content` ("" if it does not throw).
std::string ErrorOf(const std::string& content, const ColumnMap& columns = {}, std::size_t min_rows = 3,
                    const LogFormat& format = {}) {
  const std::string path = WriteTemp(content);
  try {
    ReadLogCsv(path, columns, min_rows, format);
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path, 0), 0u) << "message does not start with the file name: " << what;
    return what.substr(path.size());
  }
  ADD_FAILURE() << "no InputError for:\n" << content;
  return "";
}

TEST_F(LogCsv, ReadsColumnsAndIgnoresOthers) {
  const auto path =
      WriteTemp("t,extra,u,y,p\n0,9,0.5,0.001,10\n0.001,9,0.5,0.002,20\n0.002,9,-0.5,0.003,30\n");
  const LogData log = ReadLogCsv(path);
  EXPECT_EQ(log.path, path);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log.t, (std::vector<double>{0, 0.001, 0.002}));
  EXPECT_EQ(log.u, (std::vector<double>{0.5, 0.5, -0.5}));
  EXPECT_EQ(log.y, (std::vector<double>{0.001, 0.002, 0.003}));
  EXPECT_EQ(log.p, (std::vector<double>{10, 20, 30}));
  EXPECT_TRUE(log.r.empty());  // optional and absent
  EXPECT_FALSE(log.irregular);
  // 0.002 − 0.001 and 0.001 − 0 differ in the last bits only; the median is one of them.
  EXPECT_NEAR(log.median_dt, 0.001, 1e-15);
}

TEST_F(LogCsv, ParsesNumbersExactly) {
  // from_chars is correctly rounded: the parsed doubles equal the literals' nearest doubles.
  const auto path = WriteTemp("t,u,y\n0,1e-3,0.1\n1e-4,+2.5,-3.0e-7\n2e-4,4.9999999999999991,1e-320\n");
  const LogData log = ReadLogCsv(path);
  EXPECT_EQ(log.u[0], 1e-3);
  EXPECT_EQ(log.y[0], 0.1);
  EXPECT_EQ(log.u[1], 2.5);
  EXPECT_EQ(log.y[1], -3.0e-7);
  EXPECT_EQ(log.u[2], 4.9999999999999991);
  EXPECT_EQ(log.y[2], 1e-320);  // subnormal is a valid (if silly) value, not an error
}

TEST_F(LogCsv, ColumnMapRenamesColumns) {
  const auto path = WriteTemp("t_s,vir_V,qm_m,y\n0,1,2,99\n1,1,3,99\n2,1,4,99\n");
  const LogData log = ReadLogCsv(path, ColumnMap::Parse("t=t_s, u=vir_V ,y=qm_m"));
  EXPECT_EQ(log.t, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(log.y, (std::vector<double>{2, 3, 4}));  // qm_m, not the column named y
}

TEST_F(LogCsv, ColumnMapParse) {
  const ColumnMap m = ColumnMap::Parse("t=t_s,u=vir_V,y=qm_m,r=\"ref m\"");
  EXPECT_EQ(m.NameOf("t"), "t_s");
  EXPECT_EQ(m.NameOf("r"), "ref m");
  EXPECT_EQ(m.NameOf("p"), "p");  // unmapped: its own name
  EXPECT_TRUE(ColumnMap::Parse("").names.empty());
  const auto error_of = [](const std::string& spec) {
    try {
      ColumnMap::Parse(spec);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("x=foo").find("unknown logical column 'x'"), std::string::npos) << error_of("x=foo");
  EXPECT_NE(error_of("t").find("'t' has no '='"), std::string::npos);
  EXPECT_NE(error_of("t=").find("no header name for 't'"), std::string::npos);
  EXPECT_NE(error_of("t=a,t=b").find("'t' is mapped twice"), std::string::npos);
  EXPECT_NE(error_of("t=a,u=a").find("mapped to both t and u"), std::string::npos);
  EXPECT_NE(error_of("t=a,,u=b").find("has no '='"), std::string::npos);
  EXPECT_NE(error_of("t=a;u=b").find("pairs are separated by ',', not ';'"), std::string::npos);
}

TEST_F(LogCsv, MappedColumnMissing) {
  const std::string e = ErrorOf("t,u,y\n0,0,0\n1,0,0\n2,0,0\n", ColumnMap::Parse("y=qm_m"));
  EXPECT_EQ(e.rfind(":1:1: missing column 'qm_m' (mapped to y)", 0), 0u) << e;
  EXPECT_NE(e.find("header has: 't', 'u', 'y'"), std::string::npos) << e;
  // An explicitly mapped optional column must exist too.
  const std::string e2 = ErrorOf("t,u,y\n0,0,0\n1,0,0\n2,0,0\n", ColumnMap::Parse("r=ref"));
  EXPECT_NE(e2.find("missing column 'ref' (mapped to r)"), std::string::npos) << e2;
}

TEST_F(LogCsv, ToleratesCrlfBomSpacesQuotesAndTrailingEmptyLines) {
  const auto path =
      WriteTemp("\xEF\xBB\xBF\"t\", \"u\" ,y\r\n 0 , 0.5,\"1\"\r\n1,0.5,2\r\n2 ,0.5, 3\r\n\r\n\n  \n");
  const LogData log = ReadLogCsv(path);
  EXPECT_EQ(log.t, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(log.u, (std::vector<double>{0.5, 0.5, 0.5}));
  EXPECT_EQ(log.y, (std::vector<double>{1, 2, 3}));
}

TEST_F(LogCsv, NoFinalNewlineAndQuotedCommaInIgnoredColumn) {
  const auto path = WriteTemp("t,note,u,y\n0,\"a, b\",0,0\n1,\"say \"\"hi\"\"\",0,0\n2,x,0,1");
  const LogData log = ReadLogCsv(path);
  EXPECT_EQ(log.y, (std::vector<double>{0, 0, 1}));
}

TEST_F(LogCsv, IrregularFlag) {
  // One interval 2 % long: irregular. Intervals alternating ±0.25 %: regular (1 % rule).
  std::string a = "t,u,y\n", b = "t,u,y\n";
  double ta = 0, tb = 0;
  for (int k = 0; k < 100; ++k) {
    a += std::to_string(ta) + ",0,0\n";
    b += std::to_string(tb) + ",0,0\n";
    ta += (k == 50 ? 1.02e-4 : 1e-4) * 1e3;  // printed with 6 decimals: work in ms
    tb += (k % 2 ? 1.0025e-4 : 0.9975e-4) * 1e3;
  }
  const LogData la = ReadLogCsv(WriteTemp(a, "a.csv"));
  const LogData lb = ReadLogCsv(WriteTemp(b, "b.csv"));
  EXPECT_TRUE(la.irregular);
  EXPECT_NEAR(la.median_dt, 0.1, 1e-6);  // 6-decimal printing: |error| ≤ 1e-6
  EXPECT_FALSE(lb.irregular);
  EXPECT_NEAR(lb.median_dt, 0.1, 0.00025 + 2e-6);  // either of the two interval lengths
}

TEST_F(LogCsv, EmptyFile) {
  EXPECT_EQ(ErrorOf(""), ":1:1: empty file, expected a header row naming the columns t,u,y");
  EXPECT_EQ(ErrorOf("\n \r\n"), ":1:1: empty file, expected a header row naming the columns t,u,y");
  EXPECT_EQ(ErrorOf("\xEF\xBB\xBF"), ":1:1: empty file, expected a header row naming the columns t,u,y");
}

TEST_F(LogCsv, MissingHeader) {
  const std::string e = ErrorOf("0,0.5,0.001\n1,0.5,0.002\n2,0.5,0.003\n");
  EXPECT_EQ(e.rfind(":1:1: missing header row: line 1 holds numbers ('0', '0.5', '0.001')", 0), 0u) << e;
  EXPECT_EQ(ErrorOf("\nt,u,y\n0,0,0\n"), ":1:1: line 1 is empty, expected a header row");
}

TEST_F(LogCsv, MissingRequiredColumn) {
  const std::string e = ErrorOf("t,u,x\n0,0,0\n1,0,0\n2,0,0\n");
  EXPECT_EQ(e.rfind(":1:1: missing required column 'y' (header has: 't', 'u', 'x')", 0), 0u) << e;
  EXPECT_NE(e.find("--columns y=NAME"), std::string::npos) << e;
  const std::string e2 = ErrorOf("T,u,y\n0,0,0\n1,0,0\n2,0,0\n");
  EXPECT_NE(e2.find("missing required column 't'"), std::string::npos) << e2;
  EXPECT_NE(e2.find("did you mean 'T'?"), std::string::npos) << e2;
}

TEST_F(LogCsv, DuplicatedColumn) {
  // "y" twice: the mapping uses y, so which one is meant is ambiguous. Column 7 = the second y.
  EXPECT_EQ(ErrorOf("t,u,y,y\n0,0,0,0\n1,0,0,0\n2,0,0,0\n"),
            ":1:7: duplicated column 'y' (fields 3 and 4), which one is y?");
  // A duplicated column that nothing uses is ignored.
  const LogData log = ReadLogCsv(WriteTemp("t,u,y,x,x\n0,0,0,1,2\n1,0,0,1,2\n2,0,0,1,2\n"));
  EXPECT_EQ(log.size(), 3u);
}

TEST_F(LogCsv, FieldNotANumber) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,abc,0\n2,0,0\n"), ":3:3: column 'u': expected a number, got 'abc'");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,0,1.5mm\n2,0,0\n"), ":3:5: column 'y': expected a number, got '1.5mm'");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,,0\n2,0,0\n"),
            ":3:3: column 'u': expected a number, got an empty field");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,0x10,0\n2,0,0\n"), ":3:3: column 'u': expected a number, got '0x10'");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,+-1,0\n2,0,0\n"), ":3:3: column 'u': expected a number, got '+-1'");
}

TEST_F(LogCsv, NanAndInf) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,0,nan\n2,0,0\n"),
            ":3:5: column 'y': expected a finite number, got 'nan'");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,-inf,0\n2,0,0\n"),
            ":3:3: column 'u': expected a finite number, got '-inf'");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1e400,0,0\n2,0,0\n"),
            ":3:1: column 't': expected a finite number, got '1e400'");
}

TEST_F(LogCsv, WrongNumberOfFields) {
  // Column of "too few" = just past the end of the line.
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,0\n2,0,0\n"),
            ":3:4: too few fields: got 2, the header has 3 ('t', 'u', 'y')");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0,7\n1,0,0\n2,0,0\n"),
            ":2:7: too many fields: the header has 3 ('t', 'u', 'y')");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n\n1,0,0\n2,0,0\n"), ":3:1: empty line inside the data, expected 3 fields");
  EXPECT_EQ(ErrorOf("t,u,y\n0,\"0,0\n1,0,0\n"), ":2:3: unterminated quote");
}

TEST_F(LogCsv, TimeNotStrictlyIncreasing) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n0.2,0,0\n0.1,0,0\n"),
            ":4:1: time not strictly increasing: t = 0.1 after t = 0.2 on line 3");
  EXPECT_EQ(ErrorOf("u,y,t\n0,0,0\n0,0,0.5\n0,0,0.5\n"),
            ":4:5: time not strictly increasing: t = 0.5 after t = 0.5 on line 3");
}

TEST_F(LogCsv, TimeStepThatOverflows) {
  // Both stamps are finite, their difference is not (a fuzz finding: it made the median
  // interval infinite downstream). The message points at the second stamp.
  const std::string msg = ErrorOf("t,u,y\n-1.7e308,0,0\n1.7e308,0,0\n1.71e308,0,0\n");
  EXPECT_EQ(msg.rfind(":3:1: time step too large: t = 1.7e308", 0), 0u) << msg;
  // The same through the in-memory parser (what the fuzzer drives).
  try {
    ParseLogCsv("t,u,y\n-1.7e308,0,0\n1.7e308,0,0\n1.71e308,0,0\n", "mem.csv");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("mem.csv:3:1: time step too large", 0), 0u) << e.what();
  }
}

TEST_F(LogCsv, TooFewRows) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n1,0,0\n"),
            ":3:1: expected at least 3 data rows, got 2 (the data ends here)");
  EXPECT_EQ(ErrorOf("t,u,y\n"), ":1:1: expected at least 3 data rows, got 0 (the data ends here)");
  EXPECT_EQ(ReadLogCsv(WriteTemp("t,u,y\n0,0,0\n"), {}, 1).size(), 1u);
}

LogFormat WithSeparator(char sep) {
  LogFormat f;
  f.separator = sep;
  return f;
}

TEST_F(LogCsv, WrongSeparatorOrLineEnds) {
  // An explicit separator that the header does not use: the message names the one it does use
  // and the flag that reads it.
  EXPECT_EQ(
      ErrorOf("t;u;y\n0;0,5;0\n", {}, 3, WithSeparator(',')),
      ":1:2: separator looks like ';', expected ',' (--separator ,); read it with --separator ; or auto");
  EXPECT_EQ(ErrorOf("t\tu\ty\n0\t0\t0\n", {}, 3, WithSeparator(',')),
            ":1:2: separator looks like a tab, expected ',' (--separator ,); read it with --separator tab or "
            "auto");
  EXPECT_EQ(ErrorOf("t,u,y\n0,0,0\n", {}, 3, WithSeparator(';')).rfind(":1:2: separator looks like ','", 0),
            0u);
  // auto with two candidates in the header refuses to guess.
  EXPECT_EQ(ErrorOf("t,u;y\n0,0;0\n").rfind(":1:1: the header row holds more than one of", 0), 0u);
  EXPECT_EQ(ErrorOf("t,u,y\r0,0,0\r1,0,0\r"),
            ":1:6: line ends look like CR only (old Mac format), expected LF or CRLF");
}

TEST_F(LogCsv, BinaryFile) {
  EXPECT_EQ(ErrorOf(std::string("t,u,y\n0,0,0\n1,0") + '\0' + "\x01\x02"),
            ":3:4: NUL byte: this looks like a binary file, expected a CSV text log");
}

TEST_F(LogCsv, MissingFileAndDirectory) {
  const std::string missing = TempPath("does-not-exist.csv");
  try {
    ReadLogCsv(missing);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot open: No such file or directory");
  }
  const std::string dir = TempPath("a-directory");
  std::filesystem::create_directories(dir);
  EXPECT_THROW(ReadLogCsv(dir), InputError);
}

TEST_F(LogCsv, HugeSparseFileRefusedWithoutReading) {
  // 2 GB of holes: the size alone must refuse it; reading it would take seconds and 2 GB of RAM.
  const std::string path = TempPath("sparse.csv");
  const int fd = ::open(path.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  if (::ftruncate(fd, off_t{2} << 30) != 0) {
    ::close(fd);
    GTEST_SKIP() << "cannot create a 2 GB sparse file here";
  }
  ::close(fd);
  const auto start = std::chrono::steady_clock::now();
  try {
    ReadLogCsv(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        path + ": file too large to be a log (2147483648 bytes, the limit is 1 GiB = 1073741824 bytes)");
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A stat() and an open() take microseconds; reading 2 GB even from page cache takes > 0.3 s.
  EXPECT_LT(seconds, 0.1);
  std::filesystem::remove(path);
}

// ---- formats as DSPs write them (issue: a '#' line before the header was taken for the header;
// ';' and tab were refused; ms/mm logs were read as s/m)

TEST_F(LogCsv, SemicolonAndTabSeparatorsAuto) {
  const LogData a = ReadLogCsv(WriteTemp("t;u;y\n0;0.5;1e-3\n1e-4;0.5;2e-3\n2e-4;-0.5;3e-3\n", "a.csv"));
  EXPECT_EQ(a.u, (std::vector<double>{0.5, 0.5, -0.5}));
  EXPECT_EQ(a.format.separator, ';');
  // Tabs separate; an empty field between two tabs is an empty field, not a blank.
  const LogData b =
      ReadLogCsv(WriteTemp("t\tu\ty\n0\t0.5\t1e-3\n1e-4\t 0.5\t2e-3\n2e-4\t-0.5\t3e-3\n", "b.csv"));
  EXPECT_EQ(b.y, (std::vector<double>{1e-3, 2e-3, 3e-3}));
  EXPECT_EQ(b.format.separator, '\t');
  EXPECT_EQ(ErrorOf("t\tu\ty\n0\t\t0\n1\t0\t0\n2\t0\t0\n"),
            ":2:3: column 'u': expected a number, got an empty field");
  // ';' with decimal commas (a European spreadsheet): refused with the reason.
  EXPECT_EQ(ErrorOf("t;u;y\n0;0,5;0\n1;0;0\n2;0;0\n"),
            ":2:3: column 'u': expected a number, got '0,5' (a decimal comma? write the log with '.' as the "
            "decimal mark)");
}

TEST_F(LogCsv, CommentLinesBeforeHeaderAndBetweenRows) {
  const std::string path =
      WriteTemp("# DSP log, stage 3\n#   t in s\n\nt,u,y\n0,0,0\n# step here\n1e-4,1,0\n2e-4,1,1e-6\n");
  const LogData log = ReadLogCsv(path);
  EXPECT_EQ(log.size(), 3u);
  EXPECT_EQ(log.comment_lines, 3u);
  EXPECT_EQ(log.format.comment, '#');
  // Line numbers in messages count the comment lines.
  EXPECT_EQ(ErrorOf("# a\n# b\nt,u,y\n0,0,0\n1,x,0\n2,0,0\n"),
            ":5:3: column 'u': expected a number, got 'x'");
  EXPECT_EQ(ErrorOf("# only a comment\n"),
            ":2:1: only comment lines ('#'), expected a header row naming the columns t,u,y");
  EXPECT_EQ(ErrorOf("# a\n0,0,0\n1,0,0\n2,0,0\n").rfind(":2:1: missing header row: line 2 holds numbers", 0),
            0u);
  // Another comment character; with none, a '#' line is the header (and has no column t).
  LogFormat percent;
  percent.comment = '%';
  EXPECT_EQ(ReadLogCsv(WriteTemp("% matlab\nt,u,y\n0,0,0\n1,0,0\n2,0,0\n", "p.csv"), {}, 3, percent).size(),
            3u);
  LogFormat none;
  none.comment = 0;
  EXPECT_NE(ErrorOf("# x\nt,u,y\n0,0,0\n1,0,0\n2,0,0\n", {}, 3, none).find("missing required column 't'"),
            std::string::npos);
  EXPECT_EQ(LogFormat::ParseComment("none"), 0);
  EXPECT_EQ(LogFormat::ParseComment("%"), '%');
  EXPECT_THROW(LogFormat::ParseComment("-"), InputError);
  EXPECT_THROW(LogFormat::ParseComment("ab"), InputError);
  EXPECT_THROW(LogFormat::ParseComment(","), InputError);
}

TEST_F(LogCsv, UnitsConvertToSi) {
  LogFormat f;
  f.units = LogUnits::Parse("t=ms,y=mm,u=mV");
  EXPECT_EQ(f.units.r, "mm");  // r follows y
  const LogData log = ReadLogCsv(WriteTemp("t,u,y,r\n0,500,1,2\n0.1,500,2,2\n0.2,-500,3,2\n"), {}, 3, f);
  EXPECT_DOUBLE_EQ(log.t[1], 1e-4);
  EXPECT_DOUBLE_EQ(log.median_dt, 1e-4);
  EXPECT_DOUBLE_EQ(log.u[2], -0.5);
  EXPECT_DOUBLE_EQ(log.y[2], 3e-3);
  EXPECT_DOUBLE_EQ(log.r[0], 2e-3);
  EXPECT_EQ(log.format.units.Spec(), "t=ms,u=mV,y=mm,r=mm,p=Pa");
  EXPECT_DOUBLE_EQ(LogUnits::Parse("t=us").t_scale, 1e-6);
  EXPECT_DOUBLE_EQ(LogUnits::Parse("t=µs, y=µm").y_scale, 1e-6);
  // Greek mu (U+03BC) for the micro sign (U+00B5): they look the same.
  EXPECT_DOUBLE_EQ(LogUnits::Parse("t=\u03bcs, y=\u03bcm").y_scale, 1e-6);
  EXPECT_DOUBLE_EQ(LogUnits::Parse("t=\u03bcs").t_scale, 1e-6);
  EXPECT_DOUBLE_EQ(LogUnits::Parse("p=bar").p_scale, 1e5);
  EXPECT_DOUBLE_EQ(LogUnits::Parse("y=mm,r=m").r_scale, 1.0);
  EXPECT_TRUE(LogUnits::Parse("").IsSi());
  for (const char* bad : {"t=min", "y=cm", "x=m", "t", "t=ms,t=s", "u=kV"}) {
    try {
      LogUnits::Parse(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--units '", 0), 0u) << e.what();
    }
  }
  // Conversions that would break the log's invariants are refused.
  LogFormat us;
  us.units = LogUnits::Parse("t=us");
  EXPECT_NE(ErrorOf("t,u,y\n0,0,0\n1e-320,0,0\n2e-320,0,0\n", {}, 3, us)
                .find("time not strictly increasing once converted from us to s"),
            std::string::npos);
  LogFormat bar;
  bar.units = LogUnits::Parse("p=bar");
  EXPECT_NE(ErrorOf("t,u,y,p\n0,0,0,1e306\n1,0,0,0\n2,0,0,0\n", {}, 3, bar).find("column p overflows"),
            std::string::npos);
  EXPECT_EQ(LogFormat::ParseSeparator("auto"), 0);
  EXPECT_EQ(LogFormat::ParseSeparator("tab"), '\t');
  EXPECT_EQ(LogFormat::ParseSeparator(";"), ';');
  EXPECT_THROW(LogFormat::ParseSeparator("|"), InputError);
}

// A 3 s, 10 kHz step log written with time and position in the given scale (1 = SI).
std::string StepLogText(double t_per_s, double y_per_m, double u_per_V, std::size_t every = 1) {
  std::string s = "t,u,y\n";
  char buf[96];
  for (std::size_t k = 0; k <= 30000; k += every) {
    const double t = 1e-4 * static_cast<double>(k);
    const double y = t < 1.0 ? 0.0 : 1e-3 * (1.0 - std::exp(-(t - 1.0) / 0.1));
    std::snprintf(buf, sizeof buf, "%.10g,%.10g,%.10g\n", t * t_per_s, (t < 1.0 ? 0.0 : 0.3) * u_per_V,
                  y * y_per_m);
    s += buf;
  }
  return s;
}

std::string PlausibilityError(const std::string& text, const LogFormat& f = {}) {
  const LogData log = ParseLogCsv(text, "lab.csv", {}, 3, f);
  LogLimits limits;
  limits.max_abs_u = 50.0;  // 10 × a ±5 V DAC
  try {
    CheckLogPlausible(log, limits);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(LogCsv, PlausibilityReportsEveryProblemAtOnceWithTheFlagsThatFixThem) {
  LogLimits limits;
  limits.max_abs_u = 50.0;
  limits.u_rest_max = 1.0;  // 20 % of a ±5 V DAC
  // t in ms and y in mm, read as s and m: both problems in one message, then both flags together.
  const LogData both = ParseLogCsv(StepLogText(1e3, 1e3, 1), "lab.csv", {}, 3, {});
  const std::vector<LogProblem> p = LogPlausibilityProblems(both, limits);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].units, "t=ms");
  EXPECT_EQ(p[1].units, "y=mm");
  const std::string text = LogProblemsText(p);
  EXPECT_EQ(text.rfind("lab.csv: median sample interval", 0), 0u) << text;
  EXPECT_NE(text.find("\n  and lab.csv: y spans"), std::string::npos) << text;
  EXPECT_NE(text.find("(all of these at once: --units t=ms,y=mm)"), std::string::npos) << text;
  // u and y exchanged: a 1 mm step read as u (0 to 1e-3 "V") beside a 0.3 V command read as y.
  std::string swapped = "t,u,y\n";
  for (int k = 0; k < 200; ++k) {
    const double t = 1e-3 * k;
    swapped += std::to_string(t) + "," + (k < 100 ? "0" : "0.001") + "," + (k < 100 ? "0" : "0.3") + "\n";
  }
  const std::vector<LogProblem> sw =
      LogPlausibilityProblems(ParseLogCsv(swapped, "sw.csv", {}, 3, {}), limits);
  ASSERT_EQ(sw.size(), 1u) << LogProblemsText(sw);  // not also "looks like mm": the exchange explains it
  EXPECT_TRUE(sw[0].columns);
  EXPECT_NE(sw[0].message.find("u and y look exchanged; give --columns"), std::string::npos) << sw[0].message;
  // A 0–10 V valve voltage with its null at 5 V: u sits at 5 V at rest.
  std::string offset = "t,u,y\n";
  for (int k = 0; k < 200; ++k) {
    offset +=
        std::to_string(1e-3 * k) + "," + (k < 100 ? "5" : "5.3") + "," + (k < 100 ? "0" : "0.001") + "\n";
  }
  const std::vector<LogProblem> off =
      LogPlausibilityProblems(ParseLogCsv(offset, "off.csv", {}, 3, {}), limits);
  ASSERT_EQ(off.size(), 1u) << LogProblemsText(off);
  EXPECT_NE(off[0].message.find("off.csv: u sits at 5 V at rest (the median of the first 100 samples"),
            std::string::npos)
      << off[0].message;
  // The same log about 0 V is fine.
  std::string centred = "t,u,y\n";
  for (int k = 0; k < 200; ++k) {
    centred +=
        std::to_string(1e-3 * k) + "," + (k < 100 ? "0" : "0.3") + "," + (k < 100 ? "0" : "0.001") + "\n";
  }
  EXPECT_TRUE(LogPlausibilityProblems(ParseLogCsv(centred, "ok.csv", {}, 3, {}), limits).empty());
}

TEST_F(LogCsv, PlausibilityNamesTheUnitFlag) {
  EXPECT_EQ(PlausibilityError(StepLogText(1, 1, 1)), "");
  // In ms: dt 0.1 "s" over 3000 "s" (the case).
  const std::string ms = PlausibilityError(StepLogText(1e3, 1, 1));
  EXPECT_EQ(ms.rfind("lab.csv: median sample interval 0.1 s (10 Hz) over 3000 s", 0), 0u) << ms;
  EXPECT_NE(ms.find("looks like time in ms: give --units t=ms"), std::string::npos) << ms;
  // In µs, and in ms but declared as µs.
  EXPECT_NE(PlausibilityError(StepLogText(1e6, 1, 1)).find("give --units t=us"), std::string::npos);
  LogFormat us;
  us.units = LogUnits::Parse("t=us");
  EXPECT_NE(PlausibilityError(StepLogText(1, 1, 1), us).find("give --units t=s"), std::string::npos);
  // A 1 kHz log in s is fine. A 10 Hz log may be in ms (it is suggested); one sampled every
  // 1e5 "s" fits no unit, and no flag is suggested.
  EXPECT_EQ(PlausibilityError(StepLogText(1, 1, 1, 10)), "");
  EXPECT_NE(PlausibilityError("t,u,y\n0,0,0\n0.1,0,0\n0.2,0,0\n").find("10 Hz"), std::string::npos);
  const std::string slow = PlausibilityError("t,u,y\n0,0,0\n1e5,0,0\n2e5,0,0\n");
  EXPECT_NE(slow.find("1e-05 Hz"), std::string::npos) << slow;
  EXPECT_EQ(slow.find("--units"), std::string::npos) << slow;
  // In mm: a 1 mm step spans 1 "m" (the stage travels 0.1 m at most by default).
  const std::string mm = PlausibilityError(StepLogText(1, 1e3, 1));
  EXPECT_EQ(mm.rfind("lab.csv: y spans 1 m (0 to 1 m), read with y in m", 0), 0u) << mm;
  EXPECT_NE(mm.find("looks like a position in mm: give --units y=mm"), std::string::npos) << mm;
  EXPECT_NE(mm.find("--travel"), std::string::npos) << mm;
  LogFormat mm_ok;
  mm_ok.units = LogUnits::Parse("y=mm");
  EXPECT_EQ(PlausibilityError(StepLogText(1, 1e3, 1), mm_ok), "");
  // In mV: 300 mV read as 300 V.
  const std::string mv = PlausibilityError(StepLogText(1, 1, 1e3));
  EXPECT_NE(mv.find("|u| reaches 300 V"), std::string::npos) << mv;
  EXPECT_NE(mv.find("give --units u=mV"), std::string::npos) << mv;
}

}  // namespace
}  // namespace pneutune
