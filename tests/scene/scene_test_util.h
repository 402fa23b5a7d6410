// Helpers the scene tests share: editing a scene text in place and reading a file whole.
#ifndef DEMSVC_TESTS_SCENE_SCENE_TEST_UTIL_H_
#define DEMSVC_TESTS_SCENE_SCENE_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace dem::scene::testutil {

// `text` with its first `from` replaced by `to` (a test failure when `from` is not in it).
inline std::string Patch(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "patch target not found: " << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The whole file ("" when it cannot be read).
inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace dem::scene::testutil

#endif  // DEMSVC_TESTS_SCENE_SCENE_TEST_UTIL_H_
