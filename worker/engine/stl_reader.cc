#include "worker/engine/stl_reader.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace dem {
namespace {

// Welding tolerance relative to the bounding-box diagonal (see the header).
constexpr double kWeldRelTol = 1e-9;
// A triangle whose height is below this x its longest edge counts as zero-area.
constexpr double kDegenerateRelHeight = 1e-12;

struct RawTriangle {
  Vec3 v[3];
  int line = 0;  // ASCII: line of its 'facet'; 0 for binary
};

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// "path: line 12: triangle 3" or "path: triangle 3".
std::string Where(const std::string& path, int line, size_t tri) {
  std::string s = path + ": ";
  if (line > 0) s += "line " + std::to_string(line) + ": ";
  return s + "triangle " + std::to_string(tri);
}

bool IEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const unsigned char x = static_cast<unsigned char>(a[i]);
    const unsigned char y = static_cast<unsigned char>(b[i]);
    if (std::tolower(x) != std::tolower(y)) return false;
  }
  return true;
}

bool IStartsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && IEquals(s.substr(0, prefix.size()), prefix);
}

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// A token quoted for an error message: bounded, and with non-printable bytes shown as '?'
// (the token may be a piece of a binary file).
std::string Quote(std::string_view tok) {
  if (tok.empty()) return "end of file";
  std::string s = "'";
  for (size_t i = 0; i < tok.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(tok[i]);
    s += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (tok.size() > 40) s += "...";
  return s + "'";
}

// Whitespace-separated tokens with the line each starts on.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view data) : data_(data) {}

  // The next token, or an empty view at the end of the data.
  std::string_view Next() {
    while (pos_ < data_.size() && IsSpace(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    // At the end, keep the line of the last token: "line 8: expected 'endloop', got end of
    // file" points at where the file stops making sense, not at a trailing blank line.
    if (pos_ < data_.size()) token_line_ = line_;
    const size_t start = pos_;
    while (pos_ < data_.size() && !IsSpace(data_[pos_])) ++pos_;
    return data_.substr(start, pos_ - start);
  }

  // Skips the rest of the current line (the free-form name after 'solid' / 'endsolid').
  void SkipLine() {
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
  }

  int line() const { return token_line_; }

 private:
  std::string_view data_;
  size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

bool ParseDouble(std::string_view tok, double* out) {
  // from_chars rejects a leading '+', which some exporters write.
  if (tok.size() > 1 && tok[0] == '+' && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  const auto r = std::from_chars(tok.data(), end, *out);
  return r.ec == std::errc() && r.ptr == end;
}

class AsciiParser {
 public:
  AsciiParser(const std::string& path, std::string_view data, double scale)
      : path_(path), tok_(data), scale_(scale) {}

  Status Parse(std::vector<RawTriangle>* out) {
    std::string_view t = tok_.Next();
    if (!IStartsWith(t, "solid")) return Error("expected 'solid', got " + Quote(t));
    tok_.SkipLine();
    while (true) {
      t = tok_.Next();
      if (IEquals(t, "endsolid")) {
        tok_.SkipLine();
        t = tok_.Next();
        if (t.empty()) return Status::Ok();
        // Some tools concatenate several solids into one file.
        if (!IStartsWith(t, "solid"))
          return Error("expected 'solid' or the end of the file after 'endsolid', got " + Quote(t));
        tok_.SkipLine();
        continue;
      }
      if (!IEquals(t, "facet")) return Error("expected 'facet' or 'endsolid', got " + Quote(t));
      RawTriangle tri;
      tri.line = tok_.line();
      DEM_RETURN_IF_ERROR(Expect("normal"));
      // The stored normal is ignored (the winding defines it), but it must be three numbers;
      // some exporters write nan for degenerate facets, which is harmless here.
      for (int k = 0; k < 3; ++k) {
        double unused;
        DEM_RETURN_IF_ERROR(Number(&unused, /*finite=*/false));
      }
      DEM_RETURN_IF_ERROR(Expect("outer"));
      DEM_RETURN_IF_ERROR(Expect("loop"));
      for (int k = 0; k < 3; ++k) {
        DEM_RETURN_IF_ERROR(Expect("vertex"));
        DEM_RETURN_IF_ERROR(Number(&tri.v[k].x, true));
        DEM_RETURN_IF_ERROR(Number(&tri.v[k].y, true));
        DEM_RETURN_IF_ERROR(Number(&tri.v[k].z, true));
      }
      DEM_RETURN_IF_ERROR(Expect("endloop"));
      DEM_RETURN_IF_ERROR(Expect("endfacet"));
      out->push_back(tri);
    }
  }

 private:
  Status Error(const std::string& msg) const {
    return Status::InvalidArgument(path_ + ": line " + std::to_string(tok_.line()) + ": " + msg);
  }

  Status Expect(std::string_view keyword) {
    const std::string_view t = tok_.Next();
    if (IEquals(t, keyword)) return Status::Ok();
    return Error("expected '" + std::string(keyword) + "', got " + Quote(t));
  }

  // A coordinate (scaled, must be finite) or, with finite = false, any number.
  Status Number(double* out, bool finite) {
    const std::string_view t = tok_.Next();
    double v;
    if (!ParseDouble(t, &v)) return Error("expected a number, got " + Quote(t));
    if (!finite) return Status::Ok();
    if (!std::isfinite(v)) return Error("vertex coordinate " + Quote(t) + " is not finite");
    *out = v * scale_;
    if (!std::isfinite(*out))
      return Error("vertex coordinate " + Quote(t) + " overflows when scaled by " + Num(scale_));
    return Status::Ok();
  }

  const std::string& path_;
  Tokenizer tok_;
  double scale_;
};

uint32_t ReadU32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

// Little-endian IEEE float, independent of the host's byte order.
float ReadF32(const unsigned char* p) { return std::bit_cast<float>(ReadU32(p)); }

Status ParseBinary(const std::string& path, std::string_view data, double scale,
                   std::vector<RawTriangle>* out) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  const uint32_t n = ReadU32(bytes + 80);
  out->reserve(n);
  for (uint32_t t = 0; t < n; ++t) {
    const unsigned char* rec = bytes + 84 + 50 * static_cast<uint64_t>(t);
    RawTriangle tri;
    for (int k = 0; k < 3; ++k) {
      double c[3];
      for (int j = 0; j < 3; ++j) {
        const float f = ReadF32(rec + 12 + 12 * k + 4 * j);  // after the 12-byte normal
        if (!std::isfinite(f))
          return Status::InvalidArgument(Where(path, 0, t) + ", vertex " + std::to_string(k) +
                                         ": coordinate " + Num(f) + " is not finite");
        c[j] = static_cast<double>(f) * scale;
        if (!std::isfinite(c[j]))
          return Status::InvalidArgument(Where(path, 0, t) + ", vertex " + std::to_string(k) +
                                         ": coordinate " + Num(f) + " overflows when scaled by " +
                                         Num(scale));
      }
      tri.v[k] = {c[0], c[1], c[2]};
    }
    out->push_back(tri);
  }
  return Status::Ok();
}

// Welds vertices within kWeldRelTol x the bounding-box diagonal (a uniform grid with cells of
// the tolerance's size, so a match is in one of the 27 cells around a vertex) and rejects
// zero-area triangles.
Result<TriangleMesh> Weld(const std::string& path, const std::vector<RawTriangle>& raw) {
  Vec3 lo = raw[0].v[0], hi = raw[0].v[0];
  for (const RawTriangle& t : raw) {
    for (const Vec3& v : t.v) {
      lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
      hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
    }
  }
  const double tol = kWeldRelTol * Norm(hi - lo);
  if (!std::isfinite(tol))
    return Status::InvalidArgument(path + ": the mesh's extent overflows a double");
  const double cell = tol > 0 ? tol : 1.0;  // all vertices equal: one cell, exact matching
  struct CellKey {
    int64_t x, y, z;
    bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct CellHash {
    size_t operator()(const CellKey& k) const {
      uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ULL;
      h ^= static_cast<uint64_t>(k.y) + 0xBF58476D1CE4E5B9ULL + (h << 6) + (h >> 2);
      h ^= static_cast<uint64_t>(k.z) + 0x94D049BB133111EBULL + (h << 6) + (h >> 2);
      return static_cast<size_t>(h);
    }
  };
  auto key_of = [&](Vec3 v) {
    return CellKey{static_cast<int64_t>(std::floor((v.x - lo.x) / cell)),
                   static_cast<int64_t>(std::floor((v.y - lo.y) / cell)),
                   static_cast<int64_t>(std::floor((v.z - lo.z) / cell))};
  };
  std::unordered_map<CellKey, int, CellHash> head;  // first vertex of each cell's list
  std::vector<int> next;                            // next vertex in the same cell, -1 at end
  head.reserve(raw.size() * 3);

  TriangleMesh mesh;
  mesh.triangles.reserve(raw.size());
  auto find_or_add = [&](Vec3 v) {
    const CellKey k = key_of(v);
    int best = -1;
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = head.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == head.end()) continue;
          for (int i = it->second; i >= 0; i = next[i]) {
            // Lowest index wins so the result does not depend on the hash map's order.
            if (Norm2(mesh.vertices[i] - v) <= tol * tol && (best < 0 || i < best)) best = i;
          }
        }
      }
    }
    if (best >= 0) return best;
    const int id = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(v);
    const auto [it, inserted] = head.try_emplace(k, id);
    next.push_back(inserted ? -1 : it->second);
    if (!inserted) it->second = id;
    return id;
  };

  for (size_t t = 0; t < raw.size(); ++t) {
    const RawTriangle& r = raw[t];
    const std::array<int, 3> tri = {find_or_add(r.v[0]), find_or_add(r.v[1]), find_or_add(r.v[2])};
    const Vec3 a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    const double longest2 = std::max({Norm2(b - a), Norm2(c - b), Norm2(a - c)});
    const double twice_area = Norm(Cross(b - a, c - a));  // = longest edge x height
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] ||
        !(twice_area > kDegenerateRelHeight * longest2)) {
      return Status::InvalidArgument(Where(path, r.line, t) +
                                     " has zero area (collinear or coincident vertices)");
    }
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

// 20 million binary triangles (50 bytes each) and the header: more than a worker should hold
// for one wall.
constexpr std::uintmax_t kMaxStlBytes = 1000000084;

Result<std::string> ReadAll(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::NotFound(path + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    return Status::IoError(path + ": is a directory, not an STL file");
  // A device or a pipe ("/dev/zero", "/dev/stdin") would be read without end or block.
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::InvalidArgument(path + ": not a regular file, not an STL file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxStlBytes)
    return Status::InvalidArgument(path + ": " + std::to_string(size) + " bytes; an STL file of at most " +
                                   std::to_string(kMaxStlBytes) + " bytes (20 million triangles) is read");
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::IoError(path + ": cannot open for reading");
  std::ostringstream s;
  s << f.rdbuf();
  if (f.bad()) return Status::IoError(path + ": read error");
  return s.str();
}

}  // namespace

Result<TriangleMesh> ReadStl(const std::string& path, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    return Status::InvalidArgument(path + ": scale must be finite and > 0, got " + Num(scale));
  Result<std::string> file = ReadAll(path);
  if (!file.ok()) return file.status();
  const std::string_view data = *file;
  if (data.empty()) return Status::InvalidArgument(path + ": empty file, not an STL file");

  std::vector<RawTriangle> raw;
  const uint64_t size = data.size();
  const uint64_t declared =
      size >= 84 ? ReadU32(reinterpret_cast<const unsigned char*>(data.data() + 80)) : 0;
  const bool binary = size >= 84 && 84 + 50 * declared == size;
  auto binary_size_error = [&] {
    return Status::InvalidArgument(
        path + ": binary STL header declares " + std::to_string(declared) + " triangles, i.e. " +
        std::to_string(84 + 50 * declared) + " bytes, but the file has " + std::to_string(size) +
        " (truncated or not an STL file)");
  };
  if (binary) {
    DEM_RETURN_IF_ERROR(ParseBinary(path, data, scale, &raw));
  } else {
    std::string_view text = data;
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
    size_t first = 0;
    while (first < text.size() && IsSpace(text[first])) ++first;
    if (!IStartsWith(text.substr(first), "solid")) {
      if (size < 84)
        return Status::InvalidArgument(path + ": not an STL file: does not start with 'solid' " +
                                       "and is too short for binary STL (" + std::to_string(size) +
                                       " bytes < 84)");
      return binary_size_error();
    }
    // The line numbers count from the start of the file; the BOM is on line 1.
    Status s = AsciiParser(path, text, scale).Parse(&raw);
    if (!s.ok()) {
      // ASCII STL never holds a NUL byte: then it is a binary file whose header starts with
      // "solid" and whose size is wrong, and saying so is more useful than a syntax error.
      if (size >= 84 && data.find('\0') != std::string_view::npos) return binary_size_error();
      return s;
    }
  }
  if (raw.empty()) return Status::InvalidArgument(path + ": the file holds no triangles");
  return Weld(path, raw);
}

Status WriteStlAscii(const std::string& path, const TriangleMesh& mesh) {
  const int64_t nv = static_cast<int64_t>(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.triangles[t][k];
      if (i < 0 || i >= nv)
        return Status::InvalidArgument(path + ": triangle " + std::to_string(t) +
                                       ": vertex index " + std::to_string(i) +
                                       " is out of range [0, " + std::to_string(nv) + ")");
    }
  }
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return Status::IoError(path + ": cannot open for writing");
  char buf[160];
  auto put3 = [&](const char* prefix, Vec3 v) {
    std::snprintf(buf, sizeof(buf), "%s %.17g %.17g %.17g\n", prefix, v.x, v.y, v.z);
    f << buf;
  };
  f << "solid mesh\n";
  for (const auto& tri : mesh.triangles) {
    const Vec3 a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    const Vec3 n = Cross(b - a, c - a);
    const double len = Norm(n);
    put3("  facet normal", len > 0 && std::isfinite(len) ? (1.0 / len) * n : Vec3{});
    f << "    outer loop\n";
    put3("      vertex", a);
    put3("      vertex", b);
    put3("      vertex", c);
    f << "    endloop\n  endfacet\n";
  }
  f << "endsolid mesh\n";
  f.close();
  if (!f) return Status::IoError(path + ": write failed");
  return Status::Ok();
}

}  // namespace dem
