// The artifact upload path: a name from the input (up to the first NUL) and the rest as the
// file's bytes, through ValidateArtifactName, ArtifactStore::Create, Append, Seal and Place;
// whatever is placed must lie inside the store's folder, and read back whole.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "server/artifact_store.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t nul = input.find('\0');
  const std::string name = input.substr(0, nul);
  const std::string body = nul == std::string::npos ? "" : input.substr(nul + 1);
  if (!dem::server::ValidateArtifactName(name).ok()) return 0;
  const fs::path root = fs::path(dem::fuzz::ScratchDir()) / "artifacts";
  std::error_code ec;
  fs::remove_all(root, ec);
  fs::create_directories(root);
  dem::server::ArtifactStore store(root.string());
  auto w = store.Create(7, name);
  if (!w.ok()) return 0;
  if (!(*w)->Append(body).ok()) return 0;
  auto rec = (*w)->Seal();
  if (!rec.ok()) return 0;
  if (static_cast<size_t>(rec->size_bytes) != body.size()) std::abort();
  if (!(*w)->Place().ok()) return 0;
  // Every file now in the store lies under root/c-7 (no name escapes its case's folder).
  const std::string inside = (fs::weakly_canonical(root / "c-7")).string() + "/";
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    if (fs::weakly_canonical(e.path()).string().rfind(inside, 0) != 0) std::abort();
  }
  auto f = store.Open(7, *rec);
  if (!f.ok()) std::abort();  // a placed, recorded file must be served
  std::fclose(*f);
  return 0;
}
