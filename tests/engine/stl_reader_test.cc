#include "worker/engine/stl_reader.h"

#include <gtest/gtest.h>

#include <filesystem>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "worker/engine/triangle_mesh.h"

namespace dem {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "stl_reader_test_" + name;
}

std::string WriteFile(const std::string& name, const std::string& bytes) {
  const std::string path = TempPath(name);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

using Tri = std::array<Vec3, 3>;

void PutU32(std::string* s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

void PutF32(std::string* s, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  PutU32(s, u);
}

// A binary STL: 80-byte header (starting with `header`), count, 50-byte records.
std::string BinaryStl(const std::vector<Tri>& tris, const std::string& header = "binary") {
  std::string s = header;
  s.resize(80, ' ');
  PutU32(&s, static_cast<uint32_t>(tris.size()));
  for (const Tri& t : tris) {
    for (int i = 0; i < 3; ++i) PutF32(&s, 0.0f);  // normal: ignored by the reader
    for (const Vec3& v : t) {
      PutF32(&s, static_cast<float>(v.x));
      PutF32(&s, static_cast<float>(v.y));
      PutF32(&s, static_cast<float>(v.z));
    }
    s.push_back(0);
    s.push_back(0);  // attribute byte count
  }
  return s;
}

// Two separate facets of the unit square, as STL stores them (each with its own vertices).
const std::vector<Tri> kSquare = {Tri{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{1, 1, 0}},
                                  Tri{Vec3{0, 0, 0}, Vec3{1, 1, 0}, Vec3{0, 1, 0}}};

std::string AsciiFacet(const Tri& t) {
  std::string s = "facet normal 0 0 1\n outer loop\n";
  for (const Vec3& v : t) {
    s += "  vertex " + std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.z) +
         "\n";
  }
  return s + " endloop\nendfacet\n";
}

std::string AsciiStl(const std::vector<Tri>& tris) {
  std::string s = "solid test\n";
  for (const Tri& t : tris) s += AsciiFacet(t);
  return s + "endsolid test\n";
}

TriangleMesh Cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back({double(i & 1), double(i >> 1 & 1), double(i >> 2)});
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

void ExpectError(const Result<TriangleMesh>& r, const std::vector<std::string>& parts) {
  ASSERT_FALSE(r.ok()) << "expected an error containing '" << parts[0] << "'";
  for (const std::string& p : parts) {
    EXPECT_NE(r.status().message().find(p), std::string::npos)
        << "message '" << r.status().message() << "' lacks '" << p << "'";
  }
}

// ---- reading ------------------------------------------------------------------------------

TEST(StlReader, AsciiRoundTripIsExact) {
  TriangleMesh m = Cube();
  for (Vec3& v : m.vertices) v = Vec3{v.x * 0.1 + 1.0 / 3, v.y * 2.7e-3 - 5, v.z * 1e5 + 0.3};
  const std::string path = TempPath("cube.stl");
  ASSERT_TRUE(WriteStlAscii(path, m).ok());
  const Result<TriangleMesh> r = ReadStl(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->vertices.size(), 8u);
  ASSERT_EQ(r->triangles.size(), 12u);
  for (size_t t = 0; t < 12; ++t) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 want = m.vertices[m.triangles[t][k]];
      const Vec3 got = r->vertices[r->triangles[t][k]];
      EXPECT_EQ(got.x, want.x);
      EXPECT_EQ(got.y, want.y);
      EXPECT_EQ(got.z, want.z);
    }
  }
  // The welded cube is closed: every edge of every triangle has its neighbour.
  for (const WallPrimitive& p : MeshToPrimitives(*r, 0)) {
    for (int k = 0; k < 3; ++k) EXPECT_GE(p.neighbor[k], 0);
  }
}

TEST(StlReader, AsciiToleratesCaseWhitespaceSignsAndSeveralSolids) {
  const std::string text =
      "  SOLID my part (mm)\r\n"
      "FACET NORMAL 0 0 1\r\n\tOUTER LOOP\r\n"
      "\tVERTEX +0.0e0 0 0\r\n\tVERTEX 1.5E+1 0 0\r\n\tVERTEX 0 -2.5e-1 7\r\n"
      "\tENDLOOP\r\nENDFACET\r\nENDSOLID my part (mm)\r\n"
      "solid second\nfacet normal nan nan nan outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0"
      " endloop endfacet endsolid\n";
  const Result<TriangleMesh> r = ReadStl(WriteFile("forms.stl", text), 2.0);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->triangles.size(), 2u);
  EXPECT_EQ(r->vertices.size(), 5u);  // the origin is shared by both solids
  const Vec3 v1 = r->vertices[r->triangles[0][1]];
  const Vec3 v2 = r->vertices[r->triangles[0][2]];
  EXPECT_NEAR(v1.x, 30.0, 1e-12);
  EXPECT_NEAR(v2.y, -0.5, 1e-15);
  EXPECT_NEAR(v2.z, 14.0, 1e-12);
}

TEST(StlReader, BinaryWithSolidHeaderIsReadAsBinaryAndScaled) {
  // Many exporters start the binary header with "solid"; the size decides.
  const std::vector<Tri> mm = {Tri{Vec3{0, 0, 0}, Vec3{1000, 0, 0}, Vec3{1000, 500, 0}},
                               Tri{Vec3{0, 0, 0}, Vec3{1000, 500, 0}, Vec3{0, 500, 0}}};
  const std::string path = WriteFile("square_bin.stl", BinaryStl(mm, "solid exported by CAD"));
  const Result<TriangleMesh> r = ReadStl(path, 0.001);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->triangles.size(), 2u);
  ASSERT_EQ(r->vertices.size(), 4u);
  const Vec3 c = r->vertices[r->triangles[0][2]];
  EXPECT_NEAR(c.x, 1.0, 1e-15);
  EXPECT_NEAR(c.y, 0.5, 1e-15);
  EXPECT_EQ(c.z, 0.0);
  // The seam's vertices are shared, so the two triangles are neighbours.
  EXPECT_EQ(r->triangles[0][0], r->triangles[1][0]);
  EXPECT_EQ(r->triangles[0][2], r->triangles[1][1]);
  const std::vector<WallPrimitive> p = MeshToPrimitives(*r, 0);
  EXPECT_EQ(p[0].neighbor[2], 1);
  EXPECT_EQ(p[1].neighbor[0], 0);
  EXPECT_NEAR(p[0].n.z, 1.0, 1e-15);
}

TEST(StlReader, WeldsExactAndNearDuplicatesOnly) {
  Result<TriangleMesh> r = ReadStl(WriteFile("square.stl", AsciiStl(kSquare)));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->vertices.size(), 4u);
  EXPECT_EQ(r->triangles.size(), 2u);

  // A copy 1e-12 away (well inside 1e-9 x the diagonal) is welded; 1e-6 away is not.
  auto with_offset = [](double e) {
    std::vector<Tri> t = kSquare;
    t[1][1].x += e;
    t[1][0].y -= e;
    std::string s = "solid s\n";
    for (const Tri& tri : t) {
      s += "facet normal 0 0 1 outer loop\n";
      for (const Vec3& v : tri) {
        char buf[128];
        std::snprintf(buf, sizeof(buf), "vertex %.17g %.17g %.17g\n", v.x, v.y, v.z);
        s += buf;
      }
      s += "endloop endfacet\n";
    }
    return s + "endsolid s\n";
  };
  r = ReadStl(WriteFile("near.stl", with_offset(1e-12)));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->vertices.size(), 4u);
  r = ReadStl(WriteFile("far.stl", with_offset(1e-6)));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->vertices.size(), 6u);
}

// ---- errors -------------------------------------------------------------------------------

TEST(StlReader, ErrorsNameTheFileAndThePlace) {
  const std::string missing = TempPath("does_not_exist.stl");
  Result<TriangleMesh> r = ReadStl(missing);
  ExpectError(r, {missing, "no such file"});
  EXPECT_EQ(r.status().code(), Status::Code::kNotFound);
  // A device is refused before it is read: /dev/zero had been read until memory ran out.
  ExpectError(ReadStl("/dev/zero"), {"/dev/zero: not a regular file"});
  // Past 1e9 bytes (20 million triangles), refused by its size (a sparse file: nothing written).
  const std::string huge = TempPath("huge.stl");
  std::filesystem::resize_file(WriteFile("huge.stl", "solid x\n"), 1000000085);
  ExpectError(ReadStl(huge), {huge + ": 1000000085 bytes; an STL file of at most 1000000084"});
  std::filesystem::remove(huge);

  // Line 5 is the second vertex.
  std::string text = AsciiStl(kSquare);
  text.replace(text.find("vertex", text.find("vertex") + 1), 6, "vertx");
  std::string path = WriteFile("typo.stl", text);
  ExpectError(ReadStl(path), {path + ": line 5: expected 'vertex', got 'vertx'"});

  path = WriteFile("noend.stl", "solid a\n" + AsciiFacet(kSquare[0]));
  ExpectError(ReadStl(path), {path + ": line 8: expected 'facet' or 'endsolid', got end of file"});

  path = WriteFile("short_loop.stl",
                   "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                   "endloop\nendfacet\nendsolid a\n");
  ExpectError(ReadStl(path), {path + ": line 6: expected 'vertex', got 'endloop'"});

  path = WriteFile("word.stl", "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n");
  ExpectError(ReadStl(path), {path + ": line 4: expected a number, got 'zero'"});

  path = WriteFile("nan.stl",
                   "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                   "vertex 1 nan 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a\n");
  ExpectError(ReadStl(path), {path + ": line 5: vertex coordinate 'nan' is not finite"});

  path = WriteFile("inf.stl",
                   "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                   "vertex 1 0 0\nvertex 0 1 -inf\nendloop\nendfacet\nendsolid a\n");
  ExpectError(ReadStl(path), {path + ": line 6:", "'-inf' is not finite"});

  path = WriteFile("big.stl",
                   "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                   "vertex 1e10 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a\n");
  ExpectError(ReadStl(path, 1e300), {path + ": line 5:", "overflows when scaled"});

  path = WriteFile("after_end.stl", AsciiStl(kSquare) + "garbage\n");
  ExpectError(ReadStl(path), {path + ": line 17: expected 'solid' or the end of the file"});

  path = WriteFile("empty_solid.stl", "solid a\nendsolid a\n");
  ExpectError(ReadStl(path), {path + ": the file holds no triangles"});

  path = WriteFile("empty.stl", "");
  ExpectError(ReadStl(path), {path + ": empty file"});

  path = WriteFile("tiny.stl", "hello");
  ExpectError(ReadStl(path), {path + ": not an STL file", "too short"});

  ExpectError(ReadStl(::testing::TempDir()), {"is a directory"});
  for (double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    ExpectError(ReadStl(WriteFile("square.stl", AsciiStl(kSquare)), bad), {"scale must be"});
  }
}

TEST(StlReader, DegenerateTrianglesAreRejectedByIndex) {
  std::vector<Tri> t = kSquare;
  t.push_back(Tri{Vec3{0, 0, 0}, Vec3{1, 1, 0}, Vec3{2, 2, 0}});  // collinear, triangle 2
  std::string path = WriteFile("collinear.stl", AsciiStl(t));
  ExpectError(ReadStl(path), {path + ": line 16: triangle 2 has zero area"});
  path = WriteFile("collinear_bin.stl", BinaryStl(t));
  ExpectError(ReadStl(path), {path + ": triangle 2 has zero area"});
  // Two vertices that weld into one (1e-13 apart on a mesh of size 1).
  std::string text =
      "solid a\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0\n"
      "vertex 1.0000000000001 0 0 endloop endfacet\n" +
      AsciiFacet(kSquare[1]) + "endsolid a\n";
  path = WriteFile("welded_away.stl", text);
  ExpectError(ReadStl(path), {path + ": line 2: triangle 0 has zero area"});
}

TEST(StlReader, BinaryErrors) {
  std::vector<Tri> t = kSquare;
  t[1][2].y = std::nan("");
  std::string path = WriteFile("nan_bin.stl", BinaryStl(t));
  ExpectError(ReadStl(path), {path + ": triangle 1, vertex 2: coordinate nan is not finite"});

  const std::string good = BinaryStl(kSquare);
  path = WriteFile("truncated.stl", good.substr(0, good.size() - 10));
  ExpectError(ReadStl(path), {path + ": binary STL header declares 2 triangles, i.e. 184 bytes, "
                                     "but the file has 174 (truncated"});
  // The same with a header that starts with "solid": still reported as a truncated binary.
  const std::string solid = BinaryStl(kSquare, "solid part");
  path = WriteFile("truncated_solid.stl", solid.substr(0, solid.size() - 1));
  ExpectError(ReadStl(path), {path + ": binary STL header declares 2 triangles", "truncated"});
  path = WriteFile("long.stl", good + "x");
  ExpectError(ReadStl(path), {path + ": binary STL header declares 2 triangles"});

  path = WriteFile("zero_bin.stl", BinaryStl({}));
  ExpectError(ReadStl(path), {path + ": the file holds no triangles"});

  std::string huge = good;
  huge[80] = huge[81] = huge[82] = huge[83] = '\xff';  // 4294967295 triangles declared
  path = WriteFile("huge_count.stl", huge);
  ExpectError(ReadStl(path), {path + ": binary STL header declares 4294967295 triangles"});
}

// Whatever the bytes, ReadStl returns (a mesh or an error naming the file); it never crashes.
TEST(StlReader, NeverCrashesOnTruncatedOrRandomBytes) {
  const std::string ascii = AsciiStl(kSquare);
  const std::string binary = BinaryStl(kSquare, "solid x");
  int ok = 0;
  for (const std::string* full : {&ascii, &binary}) {
    for (size_t n = 0; n < full->size(); ++n) {
      const std::string path = WriteFile("cut.stl", full->substr(0, n));
      const Result<TriangleMesh> r = ReadStl(path);
      if (r.ok()) {
        ++ok;
        EXPECT_EQ(r->triangles.size(), 2u);
      } else {
        EXPECT_EQ(r.status().message().rfind(path + ": ", 0), 0u) << r.status().message();
      }
    }
  }
  // Only cuts inside the name after the final 'endsolid' still give the complete mesh.
  EXPECT_LE(ok, 6);
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 300; ++trial) {
    std::string bytes(rng() % 400, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    if (trial % 2 == 0) bytes.replace(0, std::min<size_t>(5, bytes.size()), "solid");
    const Result<TriangleMesh> r = ReadStl(WriteFile("random.stl", bytes));
    if (r.ok()) {
      EXPECT_FALSE(r->triangles.empty());
    }
  }
}

// ---- writing ------------------------------------------------------------------------------

TEST(StlWriter, RejectsBadIndicesAndUnwritablePaths) {
  TriangleMesh m = Cube();
  m.triangles[3][1] = 8;
  Status s = WriteStlAscii(TempPath("bad.stl"), m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("triangle 3: vertex index 8 is out of range [0, 8)"),
            std::string::npos)
      << s.message();
  s = WriteStlAscii(TempPath("no_such_dir/x.stl"), Cube());
  EXPECT_EQ(s.code(), Status::Code::kIoError);
  EXPECT_NE(s.message().find("no_such_dir/x.stl"), std::string::npos);
}

}  // namespace
}  // namespace dem
