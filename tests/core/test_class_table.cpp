#include <gtest/gtest.h>

#include "engine/core/class_table.h"
#include "engine/core/error.h"

using namespace rescan;

TEST(ClassTable, Nyu40Defaults) {
  const ClassTable t = ClassTable::nyu40();
  EXPECT_EQ(t.entries().size(), 41u);
  EXPECT_EQ(t.name(5), "chair");
  EXPECT_EQ(t.name(40), "otherprop");
  EXPECT_EQ(t.idOf("night_stand"), 32);
  EXPECT_EQ(t.name(77), "class77");
  EXPECT_FALSE(t.idOf("spaceship").has_value());
}

TEST(ClassTable, ParsesRescanClassFileIgnoringOtherLines) {
  const ClassTable t = ClassTable::parse("rsdb 1.0\nclass wall 1\r\nclass chair 5\n\nclass mug 41\n", "nyu40_classes.txt");
  ASSERT_EQ(t.entries().size(), 3u);
  EXPECT_EQ(t.name(41), "mug");
  EXPECT_EQ(t.color(5), ClassTable::nyu40().color(5));
}

TEST(ClassTable, MalformedLinesNameFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      ClassTable::parse(text, "x/nyu40_classes.txt");
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("class wall\n").find("x/nyu40_classes.txt:1"), std::string::npos);
  EXPECT_NE(message("class wall 1\nclass floor two\n").find(":2"), std::string::npos);
  EXPECT_NE(message("class wall 1\nclass floor 1\n").find("duplicate"), std::string::npos);
  EXPECT_NE(message("class wall -3\n").find("0..65535"), std::string::npos);
  EXPECT_NE(message("rsdb 1.0\n").find("no 'class"), std::string::npos);
}

TEST(StaticClasses, ReferenceDefault) {
  const StaticClassSet s = defaultStaticClasses();
  for (int id : {0, 1, 2, 3, 8, 9, 10, 11, 12, 15, 22}) EXPECT_TRUE(s.count(id)) << id;
  for (int id : {4, 5, 6, 7, 14, 32, 35}) EXPECT_FALSE(s.count(id)) << id;
}
