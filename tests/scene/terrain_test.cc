// The terrain library (worker/terrain/terrain.h): rasters read through GDAL into the grid the
// engine meshes, against a plane whose heights are known everywhere; windows, resampling, no
// data; polygons; and the placer's grid of many triangles against a brute-force check.
#include "worker/terrain/terrain.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "worker/engine/triangle_mesh.h"
#include "worker/scene/insertion.h"

namespace dem::terrain {
namespace {

// z = 100 + 0.3 x' - 0.2 y' (x', y' from the raster's first node), pixel centres on the nodes
// (x0 + i dx, y0 + j dy); node (3, 2) has no data when `hole`.
std::string WritePlane(const std::string& name, int nx, int ny, double dx, int epsg,
                       bool hole = false) {
  GDALAllRegister();
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.c_str(), nx, ny, 1, GDT_Float64, nullptr);
  const double x0 = 600000, y0 = 4000000;
  double gt[6] = {x0 - dx / 2, dx, 0, y0 + (ny - 0.5) * dx, 0, -dx};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(epsg);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  ds->SetProjection(wkt);
  CPLFree(wkt);
  GDALRasterBand* b = ds->GetRasterBand(1);
  b->SetNoDataValue(-9999);
  std::vector<double> v(static_cast<size_t>(nx) * ny);
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) {
      const int j = ny - 1 - r;
      v[static_cast<size_t>(r) * nx + c] = hole && c == 3 && j == 2 ? -9999 : 100 + 0.3 * c * dx - 0.2 * j * dx;
    }
  EXPECT_EQ(b->RasterIO(GF_Write, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float64, 0, 0), CE_None);
  GDALClose(ds);
  return path;
}

double Plane(double x, double y) { return 100 + 0.3 * (x - 600000) - 0.2 * (y - 4000000); }

TEST(TerrainTest, ARasterReadsBackAsItsNodesWithItsCrs) {
  const std::string path = WritePlane("plane.tif", 21, 11, 5.0, 32633);
  Result<Grid> g = ReadGrid(path, {}, "walls[0].file");
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_EQ(g->nx, 21);
  EXPECT_EQ(g->ny, 11);
  EXPECT_DOUBLE_EQ(g->x0, 600000);
  EXPECT_DOUBLE_EQ(g->y0, 4000000);
  OGRSpatialReference srs;
  srs.importFromWkt(g->crs_wkt.c_str());
  EXPECT_STREQ(srs.GetAuthorityCode(nullptr), "32633");
  // Bilinear is exact on a plane, anywhere inside; NaN outside.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(600000, 600100), uy(4000000, 4000050);
  for (int k = 0; k < 200; ++k) {
    const double x = ux(rng), y = uy(rng);
    EXPECT_NEAR(g->Height(x, y), Plane(x, y), 1e-9) << x << " " << y;
  }
  EXPECT_TRUE(std::isnan(g->Height(599999, 4000010)));
  EXPECT_TRUE(std::isnan(g->Height(600010, 4000051)));
}

TEST(TerrainTest, AWindowKeepsTheNodesInsideAndACellResamples) {
  const std::string path = WritePlane("plane_w.tif", 21, 11, 5.0, 32633);
  ReadOptions o;
  o.has_window = true;
  const double w[4] = {600012, 4000003, 600061, 4000030};  // nodes x 15..60, y 5..30
  std::copy(w, w + 4, o.window);
  Result<Grid> g = ReadGrid(path, o, "f");
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_EQ(g->nx, 10);
  EXPECT_EQ(g->ny, 6);
  EXPECT_DOUBLE_EQ(g->x0, 600015);
  EXPECT_DOUBLE_EQ(g->y0, 4000005);
  EXPECT_NEAR(g->At(0, 0), Plane(600015, 4000005), 1e-9);
  o.cell = 2.0;
  Result<Grid> r = ReadGrid(path, o, "f");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->nx, 23);  // 45 m / 2 m + 1
  EXPECT_EQ(r->ny, 13);  // 25 m / 2 m + 1
  EXPECT_DOUBLE_EQ(r->dx, 2.0);
  for (int j = 0; j < r->ny; ++j)
    for (int i = 0; i < r->nx; ++i)
      EXPECT_NEAR(r->At(i, j), Plane(r->x0 + 2.0 * i, r->y0 + 2.0 * j), 1e-9);
  o.window[0] = 0;
  o.window[2] = 10;
  Result<Grid> off = ReadGrid(path, o, "walls[1].file");
  ASSERT_FALSE(off.ok());
  EXPECT_NE(off.status().message().find("walls[1].file.window: 0 x 6 nodes"), std::string::npos)
      << off.status().message();
  // Hostile sizes are refused, not cast past an int.
  const double huge[4] = {-1e300, -1e300, 1e300, 1e300};
  std::copy(huge, huge + 4, o.window);
  o.cell = 0;
  EXPECT_TRUE(ReadGrid(path, o, "f").ok());  // the whole raster
  o.cell = 1e-300;
  Result<Grid> fine = ReadGrid(path, o, "f");
  ASSERT_FALSE(fine.ok());
  EXPECT_NE(fine.status().message().find("at most 4e6 are meshed"), std::string::npos)
      << fine.status().message();
}

TEST(TerrainTest, ANonFiniteOriginIsRefused) {
  const std::string path = WritePlane("plane_nan.tif", 5, 5, 1.0, 32633);
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_Update));
  ASSERT_NE(ds, nullptr);
  double gt[6];
  ds->GetGeoTransform(gt);
  gt[0] = std::numeric_limits<double>::quiet_NaN();
  ds->SetGeoTransform(gt);
  GDALClose(ds);
  ReadOptions o;
  Result<Grid> g = ReadGrid(path, o, "f");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("origin and pixel size must be finite"), std::string::npos)
      << g.status().message();
  o.has_window = true;
  const double w[4] = {0, 0, 1e6, 1e7};
  std::copy(w, w + 4, o.window);
  EXPECT_FALSE(ReadGrid(path, o, "f").ok());
}

TEST(TerrainTest, AGeographicCrsIsRefused) {
  const std::string path = WritePlane("plane_geo.tif", 5, 5, 0.001, 4326);
  Result<Grid> g = ReadGrid(path, {}, "walls[0].file");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("is geographic (degrees)"), std::string::npos)
      << g.status().message();
  Result<Grid> none = ReadGrid("/nonexistent.tif", {}, "walls[0].file");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("walls[0].file: /nonexistent.tif: not a raster"),
            std::string::npos);
}

TEST(TerrainTest, TheMeshHasTwoUpwardTrianglesPerCellWithData) {
  const std::string path = WritePlane("plane_hole.tif", 8, 6, 1.0, 32633, /*hole=*/true);
  Result<Grid> g = ReadGrid(path, {}, "f");
  ASSERT_TRUE(g.ok());
  EXPECT_TRUE(std::isnan(g->At(3, 2)));
  const Vec3 origin{600000, 4000000, 100};
  const TriangleMesh m = GridMesh(*g, origin);
  EXPECT_EQ(m.vertices.size(), 8u * 6u - 1u);
  EXPECT_EQ(m.triangles.size(), 2u * (7 * 5 - 4));  // the four cells around the hole dropped
  ASSERT_TRUE(ValidateTriangleMesh(m).ok());
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    const Vec3 n = Cross(b - a, c - a);
    EXPECT_GT(n.z, 0);  // counter-clockwise from above
    // On the plane, in the engine's frame.
    for (const Vec3& v : {a, b, c})
      EXPECT_NEAR(v.z + origin.z, Plane(v.x + origin.x, v.y + origin.y), 1e-9);
  }
}

TEST(TerrainTest, RingsAreaAndInside) {
  const Ring square = {{0, 0}, {2, 0}, {2, 3}, {0, 3}};
  EXPECT_DOUBLE_EQ(RingArea(square), 6.0);
  const Ring clockwise = {{0, 0}, {0, 3}, {2, 3}, {2, 0}};
  EXPECT_DOUBLE_EQ(RingArea(clockwise), 6.0);
  EXPECT_TRUE(InsideRing(square, 1, 1));
  EXPECT_FALSE(InsideRing(square, 3, 1));
  const Ring ell = {{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 4}, {0, 4}};  // an L
  EXPECT_TRUE(InsideRing(ell, 0.5, 3));
  EXPECT_FALSE(InsideRing(ell, 2, 2));
  EXPECT_DOUBLE_EQ(RingArea(ell), 7.0);
}

// The placer's grid of triangles (more than 64 of them) finds every triangle a body would
// touch: bodies placed over a bumpy terrain clear every triangle, by brute force.
TEST(TerrainTest, BodiesPlacedOverManyTrianglesClearEveryOne) {
  Grid g;
  g.nx = 21;
  g.ny = 21;
  g.dx = g.dy = 0.1;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) g.z.push_back(0.05 * std::sin(3.0 * i * 0.1) * std::cos(2.0 * j * 0.1));
  const TriangleMesh mesh = GridMesh(g, Vec3{});
  ASSERT_EQ(mesh.triangles.size(), 800u);
  std::vector<WallPrimitive> prims = MeshToPrimitives(mesh, 0);
  ClumpTemplate t;
  t.name = "ball";
  t.spheres.push_back({Eigen::Vector3d::Zero(), 0.02});
  Result<PreparedClump> pc = PrepareClump(t, 2500);
  ASSERT_TRUE(pc.ok());
  scene::BodyPlacer placer(prims, pc->bounding_radius);
  scene::PlacementRequest req;
  req.name = "test";
  req.shapes.push_back({&*pc, 0, 0, 0, 1.0});
  req.count = 300;
  req.lo = Eigen::Vector3d(0.05, 0.05, -0.06);
  req.hi = Eigen::Vector3d(1.95, 1.95, 0.2);
  std::vector<BodyInit> out;
  scene::PlacementReport report;
  ASSERT_TRUE(placer.Place(req, &out, &report).ok());
  ASSERT_EQ(out.size(), 300u);
  int below = 0;
  for (const BodyInit& b : out) {
    const Vec3 x{b.position.x(), b.position.y(), b.position.z()};
    for (const WallPrimitive& p : prims) {
      TriangleFeature f;
      const Vec3 q = ClosestPoint(p, Vec3{}, x, &f);
      ASSERT_GE(Norm(x - q), 0.02 - 1e-12) << "a body overlaps a triangle";
    }
    below += x.z < g.Height(x.x, x.y);
  }
  EXPECT_GT(below, 0);  // (the region reaches under the surface: the triangles were tested)
}

}  // namespace
}  // namespace dem::terrain
