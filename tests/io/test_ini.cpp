#include <gtest/gtest.h>

#include "io/ini.h"
#include "util/error.h"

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
  EXPECT_NEAR(*parse_number("deg(180)"), 3.14159265358979323846, 1e-15);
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
