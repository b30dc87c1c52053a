#include <gtest/gtest.h>

#include "io/ini.h"
#include "util/error.h"
#include "util/units.h"

using namespace ftcmc;
using namespace ftcmc::io;

TEST(Ini, SectionsCommentsAndLines) {
  const IniDoc d = IniDoc::parse_string("# header\n\ntop = 1\n[a]\nx = 2.5   # inline\n[b]\ny=hello\n", "t.ini");
  ASSERT_EQ(d.entries().size(), 3u);
  EXPECT_EQ(d.find("top")->value, "1");
  EXPECT_EQ(d.find("a.x")->value, "2.5");
  EXPECT_EQ(d.find("a.x")->line, 5);
  EXPECT_EQ(d.find("b.y")->value, "hello");
  EXPECT_EQ(d.find("b.y")->line, 7);
}

TEST(Ini, DuplicateKeyNamesBothLines) {
  try {
    IniDoc::parse_string("[a]\nx = 1\ny = 2\nx = 3\n", "dup.ini");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.key(), "a.x");
    EXPECT_NE(std::string(e.what()).find("dup.ini:4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
}

TEST(Ini, SyntaxErrorsCarryTheLine) {
  try {
    IniDoc::parse_string("[a]\nx = 1\njust words\n", "bad.ini");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
  }
  EXPECT_THROW(IniDoc::parse_string("[a\nx=1\n", "bad.ini"), InputError);
  EXPECT_THROW(IniDoc::parse_string("= 3\n", "bad.ini"), InputError);
}

TEST(Ini, StrictNumbers) {
  EXPECT_EQ(*parse_number("1.5"), 1.5);
  EXPECT_EQ(*parse_number(" -2e-3 "), -2e-3);
  EXPECT_EQ(*parse_number("+4"), 4.0);
  EXPECT_NEAR(*parse_number("deg(180)"), ftcmc::units::kPi, 1e-15);
  for (const char* bad : {"", "1.5x", "abc", "nan", "inf", "1,5", "deg()", "0x10"}) EXPECT_FALSE(parse_number(bad)) << bad;
}

TEST(Ini, ReaderRejectsUnknownAndMissingKeys) {
  const IniDoc d = IniDoc::parse_string("[s]\na = 1\nb = oops\nc = 3\n", "r.ini");
  IniReader r(d);
  EXPECT_EQ(r.number("s.a"), 1.0);
  try {
    r.number("s.b");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "s.b");
  }
  EXPECT_THROW(r.number("s.missing"), InputError);
  EXPECT_EQ(r.number_or("s.absent", 7.0), 7.0);
  try {
    r.finish();  // s.c was never read
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "s.c");
    EXPECT_EQ(e.line(), 4);
  }
}

TEST(Ini, OverridesReplaceAndAdd) {
  IniDoc d = IniDoc::parse_string("[a]\nx = 1\n", "o.ini");
  d.set("a.x", "2");
  d.set("a.y", "3");
  EXPECT_EQ(d.find("a.x")->value, "2");
  EXPECT_EQ(d.find("a.x")->origin, "--set");
  EXPECT_EQ(d.find("a.y")->value, "3");
  EXPECT_EQ(split_assignment("aircraft.mass=31.5"), std::make_pair(std::string("aircraft.mass"), std::string("31.5")));
  EXPECT_THROW(split_assignment("novalue"), InputError);
}

TEST(Ini, WholeNumbersAreWholeAndExact) {
  EXPECT_EQ(parse_integer("42"), 42);
  EXPECT_EQ(parse_integer("+7"), 7);
  EXPECT_EQ(parse_integer("-3"), -3);
  EXPECT_EQ(parse_integer("1e6"), 1000000);
  EXPECT_EQ(parse_integer("9223372036854775807"), 9223372036854775807LL);
  for (const char* bad : {"1.5", "0.5", "1e30", "1e16", "9223372036854775808", "nan", "inf", "", "7 apples", "deg(1)", "0x10"})
    EXPECT_FALSE(parse_integer(bad).has_value()) << bad;
  const IniDoc d = IniDoc::parse_string("[s]\nn = 1.5\nm = 12\n", "i.ini");
  IniReader r(d);
  EXPECT_EQ(r.integer("s.m", 1, 100), 12);
  try {
    r.integer("s.n", 1, 100);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("whole number in [1, 100]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r.integer("s.m", 1, 10), InputError);
}

TEST(Ini, OverridesThatTheTextCouldNotHoldAreRefused) {
  IniDoc d = IniDoc::parse_string("[a]\nx = 1\n", "o.ini");
  EXPECT_THROW(d.set("a.x", "1\n[b]\ny = 2"), InputError);
  EXPECT_THROW(d.set("a.x", "1 # two"), InputError);
  EXPECT_THROW(d.set("a b.x", "1"), InputError);
  EXPECT_THROW(d.set("a..x", "1"), InputError);
  EXPECT_THROW(split_assignment("a.x=\x01"), InputError);
  d.set("a.y", "deg(5), 3", "campaign.ini", 9);
  EXPECT_EQ(d.find("a.y")->origin, "campaign.ini");
  EXPECT_EQ(d.find("a.y")->line, 9);
  // What is accepted survives the stored text.
  const IniDoc back = IniDoc::parse_string(d.effective_text(), "back");
  EXPECT_EQ(back.find("a.y")->value, "deg(5), 3");
  EXPECT_EQ(back.find("a.x")->value, "1");
}

TEST(Ini, BinaryTextIsRefusedWithAnEscapedExcerpt) {
  try {
    static const char text[] = "[a]\nx = 1\n\x01\x02\x1b[31mred\xff\n";
    IniDoc::parse_string(std::string(text, sizeof text - 1), "bin.ini");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    const std::string m = e.what();
    EXPECT_NE(m.find("\\x01\\x02\\x1b[31mred\\xff"), std::string::npos) << m;
    for (char c : m) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << static_cast<int>(c);
  }
}

TEST(Ini, ListsRefuseEmptyItemsWithTheKeysLine) {
  EXPECT_EQ(split_list("a, b(1, 2),c"), (std::vector<std::string>{"a", "b(1, 2)", "c"}));
  EXPECT_EQ(split_list(""), std::vector<std::string>{});
  EXPECT_EQ(split_list("a,"), (std::vector<std::string>{"a", ""}));  // kept for the caller to refuse
  const IniDoc d = IniDoc::parse_string("[c]\nok = x, y\ntrail = x, y,\nlead = ,x\ndouble = x,,y\nblank = ,\n", "l.ini");
  IniReader r(d);
  EXPECT_EQ(r.list("c.ok"), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(r.list_or("c.none", {"z"}), std::vector<std::string>{"z"});
  const std::pair<const char*, const char*> bad[] = {
      {"c.trail", "ends with a comma"}, {"c.lead", "starts with a comma"}, {"c.double", "two commas"}, {"c.blank", "starts with a comma"}};
  for (const auto& [key, phrase] : bad) {
    try {
      (void)r.list(key);
      ADD_FAILURE() << key << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), key);
      EXPECT_GT(e.line(), 0);
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  }
}
