#include "filters/csv_table.h"

#include <gtest/gtest.h>

namespace vnmpc {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_csv(text, "r.csv");
  } catch (const CsvError& e) {
    return e.what();
  }
  return "";
}

TEST(CsvTable, ReadsHeaderAndRows) {
  const CsvTable t = parse_csv("t,y1,tau\n0,1.5,-2\n0.01, 2 ,3e-1\n", "r.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.require("tau"), 2);
  EXPECT_DOUBLE_EQ(t.rows[1][1], 2.0);
  EXPECT_EQ(t.lines[1], 3);
}

TEST(CsvTable, ANumberAboveTheLimitNamesItsLineAndColumn) {
  const std::string text = "t,y1\n0,1e15\n0.01,-1.5e15\n";
  EXPECT_NO_THROW(parse_csv(text, "r.csv"));  // no limit by default
  try {
    parse_csv(text, "r.csv", true, 1e15);
    ADD_FAILURE() << "expected a CsvError";
  } catch (const CsvError& e) {
    EXPECT_STREQ(e.what(),
                 "r.csv:3:6: expected a number within +-1e+15 in column 'y1', got '-1.5e15'");
  }
}

TEST(CsvTable, EveryMalformedInputNamesFileLineAndColumn) {
  EXPECT_EQ(error_of(""), "r.csv:1:1: empty file");
  EXPECT_EQ(error_of("t,y1\n"), "r.csv:2:1: no data rows (only a header)");
  EXPECT_EQ(error_of("t,y1\n0\n"), "r.csv:2:2: expected 2 fields, got 1");
  EXPECT_EQ(error_of("t,y1\n0,1,2\n"), "r.csv:2:5: expected 2 fields, got 3");
  EXPECT_EQ(error_of("t,y1\n0,abc\n"), "r.csv:2:3: expected a number in column 'y1', got 'abc'");
  EXPECT_EQ(error_of("t,y1\n0,nan\n"), "r.csv:2:3: NaN in column 'y1'");
  EXPECT_EQ(error_of("t,y1\n0,1e999\n"), "r.csv:2:3: number out of range in column 'y1'");
  EXPECT_EQ(error_of("t,y1\n0,\n"), "r.csv:2:3: empty field in column 'y1'");
  EXPECT_EQ(error_of("t,t\n0,1\n"), "r.csv:1:3: duplicate column 't'");
  EXPECT_EQ(error_of(std::string("t,y\x01\xff\n0,1\n", 11)),
            "r.csv:1:3: unreadable header (binary data?)");
  EXPECT_NE(error_of("t,y1\n0,1\x02\n").find("expected a number"), std::string::npos);
  EXPECT_THROW(read_csv("/nonexistent.csv"), CsvError);
  const CsvTable t = parse_csv("t\n0\n", "r.csv");
  try {
    t.require("tau");
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_STREQ(e.what(), "r.csv:1:1: missing column 'tau' (columns: t)");
  }
}

}  // namespace
}  // namespace vnmpc
