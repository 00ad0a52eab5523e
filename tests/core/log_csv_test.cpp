#include "pneutune/io/log_csv.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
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
std::string ErrorOf(const std::string& content, const ColumnMap& columns = {}, std::size_t min_rows = 3) {
  const std::string path = WriteTemp(content);
  try {
    ReadLogCsv(path, columns, min_rows);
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

TEST_F(LogCsv, WrongSeparatorOrLineEnds) {
  EXPECT_EQ(ErrorOf("t;u;y\n0;0,5;0\n"), ":1:2: separator looks like ';', expected ','");
  EXPECT_EQ(ErrorOf("t\tu\ty\n0\t0\t0\n"), ":1:2: separator looks like a tab, expected ','");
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

}  // namespace
}  // namespace pneutune
