#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "post/query.h"
#include "util/error.h"

using ftcmc::InputError;
using ftcmc::campaign::RowExpr;

namespace {
double value(const std::string& text, std::vector<double> v = {}) {
  RowExpr e = RowExpr::parse(text, "--where");
  EXPECT_EQ(e.names().size(), v.size()) << text;
  return e.eval(v.data());
}
std::string error_of(const std::string& text) {
  try {
    RowExpr::parse(text, "--where");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(RowExpr, ArithmeticFollowsTheUsualPrecedence) {
  EXPECT_DOUBLE_EQ(value("1 + 2 * 3"), 7);
  EXPECT_DOUBLE_EQ(value("(1 + 2) * 3"), 9);
  EXPECT_DOUBLE_EQ(value("2 ^ 3 ^ 2"), 512);  // right-associative
  EXPECT_DOUBLE_EQ(value("-2 ^ 2"), -4);      // the power binds tighter than the sign
  EXPECT_DOUBLE_EQ(value("8 / 4 / 2"), 1);    // left-associative
  EXPECT_DOUBLE_EQ(value("1e-1 * 10"), 1);
  EXPECT_DOUBLE_EQ(value("abs(-3) + sqrt(16) + min(2, 5) + max(2, 5)"), 14);
  EXPECT_DOUBLE_EQ(value("exp(log(3))"), 3);
}

TEST(RowExpr, ConditionsAreOneOrZeroAndNaNComparesFalse) {
  EXPECT_EQ(value("1 < 2 and 2 <= 2 and not 3 > 4"), 1);
  EXPECT_EQ(value("1 > 2 or 2 != 2"), 0);
  EXPECT_EQ(value("1 < 2 && !(1 == 2) || 0"), 1);
  EXPECT_EQ(value("1 = 1"), 1);  // '=' reads as '=='
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(value("x > 0", {nan}), 0);
  EXPECT_EQ(value("x <= 0", {nan}), 0);
  EXPECT_EQ(value("x != 0", {nan}), 0);
  EXPECT_EQ(value("isnan(x)", {nan}), 1);
  EXPECT_EQ(value("not x", {nan}), 1);  // NaN is not true
}

TEST(RowExpr, NamesAreTheColumnsInFirstUseOrder) {
  RowExpr e = RowExpr::parse("icing.eta_final * icing.kprime_scale > 0.34 and faults.elevator.loe_onset > 45 or icing.eta_final < 0",
                             "--by");
  ASSERT_EQ(e.names().size(), 3u);
  EXPECT_EQ(e.names()[0], "icing.eta_final");
  EXPECT_EQ(e.names()[1], "icing.kprime_scale");
  EXPECT_EQ(e.names()[2], "faults.elevator.loe_onset");
  const double v[] = {0.5, 1.0, 50};
  EXPECT_EQ(e.eval(v), 1);
  // "order" and "android" are names, not the operators they begin with.
  EXPECT_EQ(RowExpr::parse("order + android", "--by").names().size(), 2u);
  EXPECT_FALSE(RowExpr::parse("a + 1", "--by").is_name());
  EXPECT_TRUE(RowExpr::parse(" variant ", "--by").is_name());
}

TEST(RowExpr, WordsAreBoundToTheColumnTheyAreComparedWith) {
  RowExpr e = RowExpr::parse("variant == \"indi\" and status != 'ok'", "--where");
  e.bind_words(
      [](const void*, const std::string& column, const std::string& word) -> std::optional<double> {
        if (column == "variant" && word == "indi") return 2.0;
        if (column == "status" && word == "ok") return 0.0;
        return std::nullopt;
      },
      nullptr);
  const double v[] = {2, 1};
  EXPECT_EQ(e.eval(v), 1);
  const double w[] = {2, 0};
  EXPECT_EQ(e.eval(w), 0);
  RowExpr bad = RowExpr::parse("variant == \"nope\"", "--where");
  EXPECT_THROW(bad.bind_words([](const void*, const std::string&, const std::string&) -> std::optional<double> { return std::nullopt; },
                              nullptr),
               InputError);
  RowExpr loose = RowExpr::parse("\"indi\" + 1", "--where");
  EXPECT_THROW(loose.bind_words([](const void*, const std::string&, const std::string&) -> std::optional<double> { return 1.0; }, nullptr),
               InputError);
}

TEST(RowExpr, BadTextIsRefusedNamingTheOptionAndTheCharacter) {
  EXPECT_NE(error_of("(a").find("key '--where': '(a', at character 3: a ')' is missing"), std::string::npos) << error_of("(a");
  EXPECT_NE(error_of("a >").find("at character 4"), std::string::npos) << error_of("a >");
  EXPECT_NE(error_of("a < b < c").find("do not chain"), std::string::npos);
  EXPECT_NE(error_of("system(1)").find("no function 'system'"), std::string::npos);
  EXPECT_NE(error_of("abs(1, 2)").find("abs takes 1 argument"), std::string::npos);
  EXPECT_NE(error_of("1.2.3").find("is not a number"), std::string::npos);
  EXPECT_NE(error_of("a ; b").find("unexpected"), std::string::npos);
  EXPECT_NE(error_of("'open").find("not closed"), std::string::npos);
  EXPECT_NE(error_of("  ").find("empty"), std::string::npos);
  EXPECT_NE(error_of("and").find("where a value was expected"), std::string::npos);
}
