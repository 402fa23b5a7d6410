// The one XML escaper (model/xml.h), used by the VTK writer and demctl's reports.
#include "model/xml.h"

#include <gtest/gtest.h>

namespace dem {
namespace {

TEST(XmlEscapeTest, EscapesTheFiveCharactersAndNothingElse) {
  EXPECT_EQ(XmlEscape("a&b<c>d\"e'f"), "a&amp;b&lt;c&gt;d&quot;e&apos;f");
  // Already-escaped text is escaped again (the input is text, not markup).
  EXPECT_EQ(XmlEscape("&amp;"), "&amp;amp;");
  // UTF-8 and control characters pass through unchanged.
  EXPECT_EQ(XmlEscape("Gefälle 45° \t"), "Gefälle 45° \t");
  EXPECT_EQ(XmlEscape(""), "");
}

}  // namespace
}  // namespace dem
