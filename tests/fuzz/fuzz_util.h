// Shared by the fuzz targets: a scratch folder of this process for the readers that take a
// path (the input is written to a file there first).
#ifndef DEMSVC_TESTS_FUZZ_FUZZ_UTIL_H_
#define DEMSVC_TESTS_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace dem::fuzz {

// A folder of its own under $TMPDIR, made once and removed at exit.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    std::string templ = (std::filesystem::temp_directory_path() / "dem-fuzz-XXXXXX").string();
    if (mkdtemp(templ.data()) == nullptr) std::abort();
    static std::string keep = templ;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(keep, ec);
    });
    return templ;
  }();
  return dir;
}

// Writes the input to `name` in the scratch folder; returns its path.
inline std::string WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = ScratchDir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace dem::fuzz

#endif  // DEMSVC_TESTS_FUZZ_FUZZ_UTIL_H_
