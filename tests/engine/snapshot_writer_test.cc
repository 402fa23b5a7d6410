#include "worker/engine/snapshot_writer.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace dem {
namespace {

// Every path TempPath hands out, removed (with anything under it) once all tests have run, so
// repeated runs leave nothing behind in the temporary folder. The names carry the process id, so
// they would otherwise pile up, one set per run.
class TempFiles : public ::testing::Environment {
 public:
  static std::vector<std::string>& Paths() {
    static std::vector<std::string> paths;
    return paths;
  }
  void TearDown() override {
    for (const std::string& path : Paths()) {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
      std::filesystem::remove_all(path + ".tmp", ec);
    }
  }
};
[[maybe_unused]] ::testing::Environment* const kTempFiles =
    ::testing::AddGlobalTestEnvironment(new TempFiles);

std::string TempPath(const std::string& name) {
  std::string dir = ::testing::TempDir();
  if (!dir.empty() && dir.back() != '/') dir += '/';
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string path =
      dir + "snapshot_writer_" + std::to_string(::getpid()) + "_" + info->name() + "_" + name;
  TempFiles::Paths().push_back(path);
  return path;
}

bool Exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int CountOf(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// The whitespace-separated tokens inside <DataArray ... Name="name" ...> ... </DataArray>.
std::vector<std::string> ArrayTokens(const std::string& xml, const std::string& name) {
  const size_t at = xml.find("Name=\"" + name + "\"");
  EXPECT_NE(at, std::string::npos) << "no array " << name;
  if (at == std::string::npos) return {};
  const size_t open_end = xml.find('>', at);
  const size_t close = xml.find("</DataArray>", open_end);
  std::istringstream body(xml.substr(open_end + 1, close - open_end - 1));
  std::vector<std::string> tokens;
  for (std::string t; body >> t;) tokens.push_back(t);
  return tokens;
}

std::vector<double> Doubles(const std::string& xml, const std::string& name) {
  std::vector<double> out;
  for (const std::string& t : ArrayTokens(xml, name)) {
    char* end = nullptr;
    out.push_back(std::strtod(t.c_str(), &end));
    EXPECT_EQ(*end, '\0') << "bad double " << t << " in " << name;
  }
  return out;
}

std::vector<long long> Ints(const std::string& xml, const std::string& name) {
  std::vector<long long> out;
  for (const std::string& t : ArrayTokens(xml, name)) {
    char* end = nullptr;
    out.push_back(std::strtoll(t.c_str(), &end, 10));
    EXPECT_EQ(*end, '\0') << "bad int " << t << " in " << name;
  }
  return out;
}

// Attribute value of the first `attr="..."` after `from`.
std::string Attr(const std::string& xml, const std::string& attr, size_t from = 0) {
  const std::string key = attr + "=\"";
  const size_t at = xml.find(key, from);
  if (at == std::string::npos) return "";
  const size_t end = xml.find('"', at + key.size());
  return xml.substr(at + key.size(), end - at - key.size());
}

bool HavePython() { return std::system("command -v python3 >/dev/null 2>&1") == 0; }

// Parses `path` with Python's xml.etree; true when it is well-formed.
bool PythonParses(const std::string& path) {
  const std::string cmd =
      "python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' '" + path + "'";
  return std::system(cmd.c_str()) == 0;
}

// Two bodies (ids 0 and 1) and five spheres (2 on body 0, 3 on body 1), with values that need
// all 17 digits.
Snapshot MakeSnapshot() {
  Snapshot s;
  s.time = 0.1 + 0.2;  // 0.30000000000000004
  s.step = 123456789012;
  BodyState a;
  a.id = 0;
  a.template_id = 2;
  a.group = 0;
  a.mass = 1.0 / 3.0;
  a.position = {0.1, -2.0 / 7.0, 1e-300};
  a.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  a.velocity = {1.0 / 3.0, -0.25, M_PI};
  a.angular_velocity = {10.0 / 3.0, 0, -std::sqrt(2.0)};
  BodyState b;
  b.id = 1;
  b.template_id = 5;
  b.group = 1;
  b.mass = 2.5e-7;
  b.position = {-1.0 / 9.0, 0.5, std::exp(1.0)};
  b.orientation = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  b.velocity = {0, -1e-17, 123456.789};
  b.angular_velocity = {-7.0 / 11.0, 1.0 / 13.0, 0.0};
  s.bodies = {a, b};
  auto sphere = [](int body, double r, Eigen::Vector3d x) {
    SphereState sp;
    sp.body = body;
    sp.radius = r;
    sp.position = x;
    return sp;
  };
  s.spheres = {sphere(0, 1e-3 / 3, {0.1 + 1e-4, -2.0 / 7.0, 1e-4 / 3}),
               sphere(0, 2e-3 / 3, {0.1 - 1e-4, -2.0 / 7.0, -1e-4 / 3}),
               sphere(1, 0.1, {-1.0 / 9.0 + 0.01, 0.5, std::exp(1.0)}),
               sphere(1, 0.2, {-1.0 / 9.0, 0.5 + 0.01, std::exp(1.0)}),
               sphere(1, 0.3, {-1.0 / 9.0, 0.5, std::exp(1.0) + 0.01})};
  return s;
}

TEST(WriteSnapshotVtp, RoundTripsEveryValueExactly) {
  const Snapshot s = MakeSnapshot();
  const std::string path = TempPath("frame.vtp");
  ASSERT_TRUE(WriteSnapshotVtp(path, s).ok());
  EXPECT_FALSE(Exists(path + ".tmp"));
  const std::string xml = ReadAll(path);

  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  EXPECT_EQ(CountOf(xml, "<Piece NumberOfPoints=\"5\""), 1);
  EXPECT_EQ(CountOf(xml, "NumberOfVerts=\"5\""), 1);
  EXPECT_EQ(CountOf(xml, "<DataArray"), CountOf(xml, "</DataArray>"));
  EXPECT_NE(xml.find("</VTKFile>"), std::string::npos);

  ASSERT_EQ(Doubles(xml, "TIME"), std::vector<double>{s.time});
  EXPECT_EQ(Doubles(xml, "TimeValue"), std::vector<double>{s.time});
  EXPECT_EQ(Ints(xml, "CYCLE"), std::vector<long long>{s.step});

  const auto radius = Doubles(xml, "radius");
  const auto body_id = Ints(xml, "body_id");
  const auto group = Ints(xml, "group");
  const auto tmpl = Ints(xml, "template_id");
  const auto vel = Doubles(xml, "velocity");
  const auto omega = Doubles(xml, "angular_velocity");
  const auto quat = Doubles(xml, "orientation");
  const auto pts = Doubles(xml, "Points");
  ASSERT_EQ(radius.size(), 5u);
  ASSERT_EQ(body_id.size(), 5u);
  ASSERT_EQ(group.size(), 5u);
  ASSERT_EQ(tmpl.size(), 5u);
  ASSERT_EQ(vel.size(), 15u);
  ASSERT_EQ(omega.size(), 15u);
  ASSERT_EQ(quat.size(), 20u);
  ASSERT_EQ(pts.size(), 15u);
  for (size_t i = 0; i < 5; ++i) {
    const SphereState& sp = s.spheres[i];
    const BodyState& b = s.bodies[size_t(sp.body)];
    EXPECT_EQ(radius[i], sp.radius) << i;
    EXPECT_EQ(body_id[i], sp.body) << i;
    EXPECT_EQ(group[i], b.group) << i;
    EXPECT_EQ(tmpl[i], b.template_id) << i;
    const Eigen::Vector3d v = b.velocity + b.angular_velocity.cross(sp.position - b.position);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(pts[3 * i + k], sp.position[k]) << i << "," << k;
      EXPECT_EQ(vel[3 * i + k], v[k]) << i << "," << k;
      EXPECT_EQ(omega[3 * i + k], b.angular_velocity[k]) << i << "," << k;
    }
    EXPECT_EQ(quat[4 * i + 0], b.orientation.w());
    EXPECT_EQ(quat[4 * i + 1], b.orientation.x());
    EXPECT_EQ(quat[4 * i + 2], b.orientation.y());
    EXPECT_EQ(quat[4 * i + 3], b.orientation.z());
  }
  EXPECT_EQ(Ints(xml, "connectivity"), (std::vector<long long>{0, 1, 2, 3, 4}));
  EXPECT_EQ(Ints(xml, "offsets"), (std::vector<long long>{1, 2, 3, 4, 5}));
}

TEST(WriteSnapshotVtp, RotationAddsToSphereVelocity) {
  Snapshot s;
  BodyState b;
  b.velocity = {1, 0, 0};
  b.angular_velocity = {0, 0, 2};
  s.bodies = {b};
  SphereState sp;
  sp.body = 0;
  sp.radius = 0.5;
  sp.position = {0, 1, 0};  // w x r = (0,0,2) x (0,1,0) = (-2, 0, 0)
  s.spheres = {sp};
  const std::string path = TempPath("rot.vtp");
  ASSERT_TRUE(WriteSnapshotVtp(path, s).ok());
  EXPECT_EQ(Doubles(ReadAll(path), "velocity"), (std::vector<double>{-1, 0, 0}));
}

TEST(WriteSnapshotVtp, BodiesNeedNotBeIndexedById) {
  Snapshot s = MakeSnapshot();
  s.bodies[0].id = 7;
  s.bodies[1].id = 3;
  for (SphereState& sp : s.spheres) sp.body = sp.body == 0 ? 7 : 3;
  const std::string path = TempPath("ids.vtp");
  ASSERT_TRUE(WriteSnapshotVtp(path, s).ok());
  const std::string xml = ReadAll(path);
  EXPECT_EQ(Ints(xml, "body_id"), (std::vector<long long>{7, 7, 3, 3, 3}));
  EXPECT_EQ(Ints(xml, "template_id"), (std::vector<long long>{2, 2, 5, 5, 5}));
}

TEST(WriteSnapshotVtp, SphereOfUnknownBodyIsAnError) {
  Snapshot s = MakeSnapshot();
  s.spheres[3].body = 9;
  const std::string path = TempPath("bad.vtp");
  const Status st = WriteSnapshotVtp(path, s);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find(path), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("body 9"), std::string::npos) << st.message();
  EXPECT_FALSE(Exists(path));
  EXPECT_FALSE(Exists(path + ".tmp"));
}

TEST(WriteSnapshotVtp, EmptySnapshot) {
  const std::string path = TempPath("empty.vtp");
  ASSERT_TRUE(WriteSnapshotVtp(path, Snapshot{}).ok());
  const std::string xml = ReadAll(path);
  EXPECT_EQ(CountOf(xml, "<Piece NumberOfPoints=\"0\""), 1);
  EXPECT_TRUE(Doubles(xml, "radius").empty());
  if (HavePython()) {
    EXPECT_TRUE(PythonParses(path));
  }
}

TEST(WriteSnapshotVtp, OverwritesAnExistingFile) {
  const std::string path = TempPath("again.vtp");
  { std::ofstream(path) << "old contents that are longer than nothing"; }
  Snapshot s = MakeSnapshot();
  ASSERT_TRUE(WriteSnapshotVtp(path, s).ok());
  s.time = 2.0;
  ASSERT_TRUE(WriteSnapshotVtp(path, s).ok());
  EXPECT_EQ(Doubles(ReadAll(path), "TIME"), std::vector<double>{2.0});
  EXPECT_FALSE(Exists(path + ".tmp"));
}

TEST(WriteBodiesCsv, RoundTripsEveryValueExactly) {
  const Snapshot s = MakeSnapshot();
  const std::string path = TempPath("bodies.csv");
  ASSERT_TRUE(WriteBodiesCsv(path, s).ok());
  EXPECT_FALSE(Exists(path + ".tmp"));
  std::istringstream in(ReadAll(path));
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line,
            "id,template,group,mass_kg,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,"
            "wy_rad_s,wz_rad_s,scale");
  for (const BodyState& b : s.bodies) {
    ASSERT_TRUE(std::getline(in, line));
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
    ASSERT_EQ(f.size(), 18u) << line;
    EXPECT_EQ(std::stoi(f[0]), b.id);
    EXPECT_EQ(std::stoi(f[1]), b.template_id);
    EXPECT_EQ(std::stoi(f[2]), b.group);
    const double expected[] = {b.mass,
                               b.position.x(),
                               b.position.y(),
                               b.position.z(),
                               b.orientation.w(),
                               b.orientation.x(),
                               b.orientation.y(),
                               b.orientation.z(),
                               b.velocity.x(),
                               b.velocity.y(),
                               b.velocity.z(),
                               b.angular_velocity.x(),
                               b.angular_velocity.y(),
                               b.angular_velocity.z(),
                               b.scale};
    for (size_t k = 0; k < 15; ++k) {
      char* end = nullptr;
      const double v = std::strtod(f[3 + k].c_str(), &end);
      EXPECT_EQ(*end, '\0') << f[3 + k];
      EXPECT_EQ(v, expected[k]) << "column " << 3 + k << ": " << f[3 + k];
    }
  }
  EXPECT_FALSE(std::getline(in, line)) << "extra row: " << line;
}

TEST(WritePvd, ListsEntries) {
  const std::vector<PvdEntry> entries = {{0.0, "frames/frame_000000.vtp", 0},
                                         {1.0 / 3.0, "frames/frame_000001.vtp", 0},
                                         {1.0 / 3.0, "walls & more.vtp", 1}};
  const std::string path = TempPath("run.pvd");
  ASSERT_TRUE(WritePvd(path, entries).ok());
  EXPECT_FALSE(Exists(path + ".tmp"));
  const std::string xml = ReadAll(path);
  EXPECT_NE(xml.find("type=\"Collection\""), std::string::npos);
  EXPECT_EQ(CountOf(xml, "<DataSet "), 3);
  size_t at = 0;
  for (const PvdEntry& e : entries) {
    at = xml.find("<DataSet ", at);
    ASSERT_NE(at, std::string::npos);
    EXPECT_EQ(std::strtod(Attr(xml, "timestep", at).c_str(), nullptr), e.time);
    EXPECT_EQ(std::stoi(Attr(xml, "part", at)), e.part);
    std::string file = Attr(xml, "file", at);
    for (size_t amp; (amp = file.find("&amp;")) != std::string::npos;) file.replace(amp, 5, "&");
    EXPECT_EQ(file, e.file);
    ++at;
  }
  if (HavePython()) {
    EXPECT_TRUE(PythonParses(path));
  }
}

TEST(WritePvd, EmptyCollection) {
  const std::string path = TempPath("empty.pvd");
  ASSERT_TRUE(WritePvd(path, {}).ok());
  EXPECT_EQ(CountOf(ReadAll(path), "<DataSet "), 0);
}

// Wall 0: a plane (z = 0, normal +z). Wall 1: a rectangle and two triangles, moved by an
// offset. Wall 2: a rectangle, inactive.
struct WallScene {
  std::vector<Wall> walls;
  std::vector<WallPrimitive> prims;
  std::vector<Vec3> offsets;
  std::vector<bool> active;
};

WallScene MakeWalls() {
  WallScene w;
  WallPrimitive plane;
  plane.kind = PrimitiveKind::kPlane;
  plane.wall = 0;
  plane.a = {1, 2, 0};
  plane.n = {0, 0, 1};
  WallPrimitive rect;
  rect.kind = PrimitiveKind::kRectangle;
  rect.wall = 1;
  rect.a = {0, 0, 1};
  rect.b = {0.5, 0, 0};
  rect.c = {0, 0.25, 0};
  rect.n = {0, 0, 1};
  WallPrimitive t0;
  t0.kind = PrimitiveKind::kTriangle;
  t0.wall = 1;
  t0.a = {0, 0, 0};
  t0.b = {1, 0, 0};
  t0.c = {0, 1, 0};
  t0.n = {0, 0, 1};
  WallPrimitive t1 = t0;
  t1.a = {1, 0, 0};
  t1.b = {1, 1, 0};
  t1.c = {0, 1, 0};
  WallPrimitive rect2 = rect;
  rect2.wall = 2;
  w.prims = {plane, rect, t0, t1, rect2};
  Wall a;
  a.name = "floor";
  a.first_primitive = 0;
  a.num_primitives = 1;
  Wall b;
  b.name = "mesh";
  b.first_primitive = 1;
  b.num_primitives = 3;
  Wall c;
  c.name = "gate";
  c.first_primitive = 4;
  c.num_primitives = 1;
  w.walls = {a, b, c};
  w.offsets = {{0, 0, 0}, {0.1, 0, -0.5}, {0, 0, 0}};
  w.active = {true, true, false};
  return w;
}

TEST(WriteWallsVtp, OnePolygonPerActivePrimitive) {
  const WallScene w = MakeWalls();
  const std::string path = TempPath("walls.vtp");
  ASSERT_TRUE(WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 2.0).ok());
  EXPECT_FALSE(Exists(path + ".tmp"));
  const std::string xml = ReadAll(path);
  EXPECT_EQ(CountOf(xml, "NumberOfPolys=\"4\""), 1);
  EXPECT_EQ(CountOf(xml, "NumberOfPoints=\"14\""), 1);  // 4 + 4 + 3 + 3
  EXPECT_EQ(Ints(xml, "wall_id"), (std::vector<long long>{0, 1, 1, 1}));
  EXPECT_EQ(Ints(xml, "kind"), (std::vector<long long>{0, 1, 2, 2}));
  EXPECT_EQ(Ints(xml, "offsets"), (std::vector<long long>{4, 8, 11, 14}));
  const auto conn = Ints(xml, "connectivity");
  ASSERT_EQ(conn.size(), 14u);
  for (size_t i = 0; i < conn.size(); ++i) EXPECT_EQ(conn[i], static_cast<long long>(i));

  const auto p = Doubles(xml, "Points");
  ASSERT_EQ(p.size(), 42u);
  auto pt = [&](int i) { return Vec3{p[3 * i], p[3 * i + 1], p[3 * i + 2]}; };
  // Plane: a square of half size 2 about (1, 2, 0) in z = 0, wound about +z.
  Vec3 centre;
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(pt(i).z, 0.0);
    centre += 0.25 * pt(i);
  }
  EXPECT_NEAR(centre.x, 1, 1e-12);
  EXPECT_NEAR(centre.y, 2, 1e-12);
  EXPECT_NEAR(Norm(pt(1) - pt(0)), 4, 1e-12);
  EXPECT_NEAR(Norm(pt(3) - pt(0)), 4, 1e-12);
  const Vec3 normal = Cross(pt(1) - pt(0), pt(3) - pt(0));
  EXPECT_NEAR(normal.z, 16, 1e-12);
  // Rectangle, displaced by (0.1, 0, -0.5).
  const Vec3 off = w.offsets[1];
  const Vec3 r = w.prims[1].a + off;
  const Vec3 expected_rect[] = {r - w.prims[1].b - w.prims[1].c, r + w.prims[1].b - w.prims[1].c,
                                r + w.prims[1].b + w.prims[1].c, r - w.prims[1].b + w.prims[1].c};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(pt(4 + i).x, expected_rect[i].x) << i;
    EXPECT_EQ(pt(4 + i).y, expected_rect[i].y) << i;
    EXPECT_EQ(pt(4 + i).z, expected_rect[i].z) << i;
  }
  // Triangles.
  const Vec3 tri[] = {w.prims[2].a, w.prims[2].b, w.prims[2].c,
                      w.prims[3].a, w.prims[3].b, w.prims[3].c};
  for (int i = 0; i < 6; ++i) {
    const Vec3 e = tri[i] + off;
    EXPECT_EQ(pt(8 + i).x, e.x) << i;
    EXPECT_EQ(pt(8 + i).y, e.y) << i;
    EXPECT_EQ(pt(8 + i).z, e.z) << i;
  }
  if (HavePython()) {
    EXPECT_TRUE(PythonParses(path));
  }
}

TEST(WriteWallsVtp, TiltedPlaneSquareIsPerpendicularToNormal) {
  WallScene w;
  WallPrimitive plane;
  plane.kind = PrimitiveKind::kPlane;
  plane.a = {0.3, -0.2, 0.7};
  const double s = 1 / std::sqrt(14.0);
  plane.n = {s, -2 * s, 3 * s};
  w.prims = {plane};
  Wall wall;
  wall.num_primitives = 1;
  w.walls = {wall};
  w.offsets = {{0, 0, 1}};
  w.active = {true};
  const std::string path = TempPath("tilted.vtp");
  ASSERT_TRUE(WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 0.5).ok());
  const auto p = Doubles(ReadAll(path), "Points");
  ASSERT_EQ(p.size(), 12u);
  auto pt = [&](int i) { return Vec3{p[3 * i], p[3 * i + 1], p[3 * i + 2]}; };
  const Vec3 c = plane.a + w.offsets[0];
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(Dot(pt(i) - c, plane.n), 0, 1e-12) << i;
    EXPECT_NEAR(Norm(pt(i) - c), 0.5 * std::sqrt(2.0), 1e-12) << i;
  }
  const Vec3 normal = Cross(pt(1) - pt(0), pt(3) - pt(0));
  EXPECT_NEAR(Dot(normal, plane.n), 1.0, 1e-12);  // side 1, wound about n
}

TEST(WriteWallsVtp, NoActiveWalls) {
  WallScene w = MakeWalls();
  w.active = {false, false, false};
  const std::string path = TempPath("none.vtp");
  ASSERT_TRUE(WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 1.0).ok());
  const std::string xml = ReadAll(path);
  EXPECT_EQ(CountOf(xml, "NumberOfPolys=\"0\""), 1);
  EXPECT_TRUE(Ints(xml, "wall_id").empty());
}

TEST(WriteWallsVtp, MismatchedInputsAreErrors) {
  const std::string path = TempPath("bad_walls.vtp");
  {
    WallScene w = MakeWalls();
    w.offsets.pop_back();
    const Status st = WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 1.0);
    EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
    EXPECT_NE(st.message().find(path), std::string::npos) << st.message();
  }
  {
    WallScene w = MakeWalls();
    w.active.push_back(true);
    EXPECT_EQ(WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 1.0).code(),
              Status::Code::kInvalidArgument);
  }
  {
    WallScene w = MakeWalls();
    w.walls[2].num_primitives = 2;  // runs past the end of prims
    const Status st = WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 1.0);
    EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
    EXPECT_NE(st.message().find("gate"), std::string::npos) << st.message();
  }
  EXPECT_FALSE(Exists(path));
}

TEST(Writers, UnwritablePathNamesThePath) {
  const std::string path = TempPath("no_such_dir") + "/sub/out.file";
  const Snapshot s = MakeSnapshot();
  const WallScene w = MakeWalls();
  const Status results[] = {
      WriteSnapshotVtp(path, s), WriteBodiesCsv(path, s), WritePvd(path, {{0, "a.vtp", 0}}),
      WriteWallsVtp(path, w.walls, w.prims, w.offsets, w.active, 1.0)};
  for (const Status& st : results) {
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.code(), Status::Code::kIoError);
    EXPECT_NE(st.message().find(path), std::string::npos) << st.message();
    EXPECT_NE(st.message().find(std::strerror(ENOENT)), std::string::npos) << st.message();
  }
}

TEST(Writers, FailedRenameRemovesTheTemporaryFile) {
  // The target is a non-empty directory: the .tmp opens, but the rename onto it fails.
  const std::string dir = TempPath("occupied");
  ASSERT_EQ(::mkdir(dir.c_str(), 0755), 0);
  { std::ofstream(dir + "/keep") << "x"; }
  const Status st = WriteBodiesCsv(dir, MakeSnapshot());
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.code(), Status::Code::kIoError);
  EXPECT_NE(st.message().find("rename"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find(dir), std::string::npos) << st.message();
  EXPECT_FALSE(Exists(dir + ".tmp"));
  EXPECT_TRUE(Exists(dir + "/keep"));
}

TEST(Writers, WellFormedXmlPerPython) {
  if (!HavePython()) GTEST_SKIP() << "python3 not available";
  const std::string vtp = TempPath("frame.vtp");
  ASSERT_TRUE(WriteSnapshotVtp(vtp, MakeSnapshot()).ok());
  EXPECT_TRUE(PythonParses(vtp));
  // Check the structure too: one Piece with 5 points and every array's tuple count.
  const std::string script =
      "import sys, xml.etree.ElementTree as E\n"
      "r = E.parse(sys.argv[1]).getroot()\n"
      "assert r.tag == 'VTKFile' and r.get('type') == 'PolyData'\n"
      "p = r.find('PolyData/Piece'); assert p.get('NumberOfPoints') == '5'\n"
      "comps = {'radius':1,'body_id':1,'group':1,'template_id':1,'velocity':3,\n"
      "         'angular_velocity':3,'orientation':4}\n"
      "for a in p.find('PointData'):\n"
      "    assert len(a.text.split()) == 5 * comps.pop(a.get('Name')), a.get('Name')\n"
      "assert not comps, comps\n"
      "assert len(p.find('Points/DataArray').text.split()) == 15\n"
      "t = [a for a in r.find('PolyData/FieldData') if a.get('Name') == 'TIME'][0]\n"
      "assert float(t.text) == 0.1 + 0.2\n";
  const std::string script_path = TempPath("check.py");
  { std::ofstream(script_path) << script; }
  EXPECT_EQ(std::system(("python3 '" + script_path + "' '" + vtp + "'").c_str()), 0);
}

}  // namespace
}  // namespace dem
