#include "core/markup.hpp"

#include <gtest/gtest.h>

namespace lipmotion {
namespace {

TEST(Markup, EscapesTheFiveCharactersThatCouldEndATextOrAnAttribute) {
  EXPECT_EQ(escape_markup("<a href=\"x\" title='y'>Tom & Jerry</a>"),
            "&lt;a href=&quot;x&quot; title=&#39;y&#39;&gt;Tom &amp; Jerry&lt;/a&gt;");
  EXPECT_EQ(escape_markup("plain text, Ünïcode, \t tabs"), "plain text, Ünïcode, \t tabs");
  EXPECT_EQ(escape_markup(""), "");
  EXPECT_EQ(escape_markup("&amp;"), "&amp;amp;");  // not already-escaped text: escaped again
}

}  // namespace
}  // namespace lipmotion
