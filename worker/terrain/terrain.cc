#include "worker/terrain/terrain.h"

#include <gdal_priv.h>
#include <ogr_geometry.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>

namespace dem::terrain {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMaxReadNodes = 2.5e7;
constexpr double kMaxMeshNodes = 4e6;
constexpr double kNoData = -9999;

void Init() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// The drivers a scene's files are opened with: formats that hold their data themselves. A VRT
// (or another format that names other files) could make a worker read any file on its machine
// (its environment, its tokens) into the heights its outputs echo.
const char* const kRasterDrivers[] = {"GTiff", "COG", "AAIGrid", nullptr};
const char* const kVectorDrivers[] = {"GeoJSON", "ESRI Shapefile", "GPKG", nullptr};

// GDAL's own message for the last failure, quietly (GDAL prints to stderr otherwise).
class Quiet {
 public:
  Quiet() {
    CPLErrorReset();
    CPLPushErrorHandler(CPLQuietErrorHandler);
  }
  ~Quiet() { CPLPopErrorHandler(); }
  static std::string Last() {
    const char* m = CPLGetLastErrorMsg();
    return m != nullptr && *m ? std::string(": ") + m : std::string();
  }
};

// A pixel index from a double, clamped to [lo, hi] before the cast (a window of 1e300 m or a
// cell of 1e-300 m would overflow an int).
int Clamped(double v, int lo, int hi) {
  return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// The CRS's name for messages.
std::string CrsName(const OGRSpatialReference& s) {
  const char* n = s.GetName();
  const char* code = s.GetAuthorityCode(nullptr);
  const char* auth = s.GetAuthorityName(nullptr);
  std::string out = n ? n : "unnamed CRS";
  if (code && auth) out += std::string(" (") + auth + ":" + code + ")";
  return out;
}

Status CheckCrs(const std::string& wkt, const std::string& field) {
  if (wkt.empty()) return Status::Ok();
  OGRSpatialReference srs;
  if (srs.importFromWkt(wkt.c_str()) != OGRERR_NONE)
    return Status::InvalidArgument(field + ": the raster's CRS cannot be read");
  if (srs.IsGeographic())
    return Status::InvalidArgument(
        field + ": the raster's CRS, " + CrsName(srs) +
        ", is geographic (degrees); the engine needs metres: reproject it to a projected CRS, "
        "e.g. gdalwarp -t_srs EPSG:32632 in.tif out.tif");
  const double unit = srs.GetLinearUnits(nullptr);
  if (std::abs(unit - 1.0) > 1e-9)
    return Status::InvalidArgument(field + ": the raster's CRS, " + CrsName(srs) +
                                   ", is in units of " + Num(unit) +
                                   " m; reproject it to one in metres");
  return Status::Ok();
}

}  // namespace

double Grid::Height(double x, double y) const {
  const double fx = (x - x0) / dx, fy = (y - y0) / dy;
  if (!(fx >= 0 && fy >= 0 && fx <= nx - 1 && fy <= ny - 1)) return kNaN;
  const int i = std::min(static_cast<int>(fx), nx - 2), j = std::min(static_cast<int>(fy), ny - 2);
  const double u = fx - i, v = fy - j;
  return (1 - u) * (1 - v) * At(i, j) + u * (1 - v) * At(i + 1, j) + (1 - u) * v * At(i, j + 1) +
         u * v * At(i + 1, j + 1);  // NaN next to no data
}

Result<Grid> ReadGrid(const std::string& path, const ReadOptions& o, const std::string& field) {
  Init();
  Quiet quiet;
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, kRasterDrivers, nullptr,
                 nullptr)));
  if (!ds)
    return Status::InvalidArgument(field + ": " + path +
                                   ": not a raster this build reads (GeoTIFF or ESRI ASCII grid)" +
                                   Quiet::Last());
  if (ds->GetRasterCount() < 1)
    return Status::InvalidArgument(field + ": " + path + ": the file holds no raster band");
  double gt[6] = {0, 1, 0, 0, 0, -1};
  if (ds->GetGeoTransform(gt) != CE_None)
    return Status::InvalidArgument(field + ": " + path + ": the raster is not georeferenced "
                                   "(no geotransform)");
  if (gt[2] != 0 || gt[4] != 0)
    return Status::InvalidArgument(field + ": " + path + ": a rotated raster; warp it north-up "
                                   "first (gdalwarp)");
  const char* wkt = ds->GetProjectionRef();
  Grid native;
  native.crs_wkt = wkt ? wkt : "";
  DEM_RETURN_IF_ERROR(CheckCrs(native.crs_wkt, field));
  const int cols = ds->GetRasterXSize(), rows = ds->GetRasterYSize();
  const double dx = gt[1], dy = std::abs(gt[5]);
  if (!(dx > 0 && dy > 0))
    return Status::InvalidArgument(field + ": " + path + ": the pixel size must be positive");
  if (!std::isfinite(gt[0]) || !std::isfinite(gt[3]) || !std::isfinite(dx) || !std::isfinite(dy))
    return Status::InvalidArgument(field + ": " + path + ": the raster's origin and pixel size "
                                   "must be finite numbers (set them with gdal_edit.py -a_ullr)");
  // Pixel centres: column c at x = gt0 + (c + 0.5) dx; row r (from the top) at
  // y = gt3 - (r + 0.5) dy.
  int c0 = 0, c1 = cols - 1, r0 = 0, r1 = rows - 1;
  if (o.has_window) {
    const double* w = o.window;
    if (!(w[2] > w[0] && w[3] > w[1]))
      return Status::InvalidArgument(field + ".window: [xmin, ymin, xmax, ymax] needs xmax > "
                                     "xmin and ymax > ymin");
    c0 = Clamped(std::ceil((w[0] - gt[0]) / dx - 0.5), 0, cols);
    c1 = Clamped(std::floor((w[2] - gt[0]) / dx - 0.5), -1, cols - 1);
    r0 = Clamped(std::ceil((gt[3] - w[3]) / dy - 0.5), 0, rows);
    r1 = Clamped(std::floor((gt[3] - w[1]) / dy - 0.5), -1, rows - 1);
  }
  const int nx = c1 - c0 + 1, ny = r1 - r0 + 1;
  if (nx < 2 || ny < 2)
    return Status::InvalidArgument(
        field + (o.has_window ? ".window" : "") + ": " + std::to_string(std::max(nx, 0)) +
        " x " + std::to_string(std::max(ny, 0)) +
        " nodes of the raster inside; at least 2 x 2 needed (the raster covers x " +
        Num(gt[0]) + " to " + Num(gt[0] + cols * dx) + ", y " + Num(gt[3] - rows * dy) + " to " +
        Num(gt[3]) + ")");
  if (static_cast<double>(nx) * ny > kMaxReadNodes)
    return Status::InvalidArgument(field + ": " + std::to_string(nx) + " x " +
                                   std::to_string(ny) + " nodes to read; at most 2.5e7 (give a "
                                   "window)");
  std::vector<double> buf(static_cast<size_t>(nx) * ny);
  GDALRasterBand* band = ds->GetRasterBand(1);
  if (band->RasterIO(GF_Read, c0, r0, nx, ny, buf.data(), nx, ny, GDT_Float64, 0, 0) != CE_None)
    return Status::InvalidArgument(field + ": " + path + ": cannot read the raster" + Quiet::Last());
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  native.nx = nx;
  native.ny = ny;
  native.dx = dx;
  native.dy = dy;
  native.x0 = gt[0] + (c0 + 0.5) * dx;
  native.y0 = gt[3] - (r1 + 0.5) * dy;  // the southern row
  native.z.resize(buf.size());
  for (int j = 0; j < ny; ++j) {
    const int row = ny - 1 - j;  // from the top of what was read
    for (int i = 0; i < nx; ++i) {
      const double v = buf[static_cast<size_t>(row) * nx + i];
      native.z[static_cast<size_t>(j) * nx + i] =
          (has_nodata && v == nodata) || !std::isfinite(v) ? kNaN : v;
    }
  }
  if (!(o.cell > 0)) {
    if (static_cast<double>(nx) * ny > kMaxMeshNodes)
      return Status::InvalidArgument(field + ": " + std::to_string(nx) + " x " +
                                     std::to_string(ny) + " nodes; at most 4e6 are meshed (give "
                                     "a coarser \"cell\" or a smaller window)");
    return native;
  }
  // Resampled: nodes `cell` apart over the same extent, heights bilinear.
  const double wx = (nx - 1) * dx, wy = (ny - 1) * dy;
  const int mx = Clamped(std::floor(wx / o.cell + 1e-9), 0, 1 << 24) + 1;
  const int my = Clamped(std::floor(wy / o.cell + 1e-9), 0, 1 << 24) + 1;
  if (mx < 2 || my < 2)
    return Status::InvalidArgument(field + ".cell = " + Num(o.cell) + " m leaves fewer than 2 x 2 "
                                   "nodes over the " + Num(wx) + " x " + Num(wy) + " m read");
  if (static_cast<double>(mx) * my > kMaxMeshNodes)
    return Status::InvalidArgument(field + ".cell = " + Num(o.cell) + " m gives " +
                                   std::to_string(mx) + " x " + std::to_string(my) +
                                   " nodes; at most 4e6 are meshed");
  Grid g;
  g.crs_wkt = native.crs_wkt;
  g.nx = mx;
  g.ny = my;
  g.dx = g.dy = o.cell;
  g.x0 = native.x0;
  g.y0 = native.y0;
  g.z.resize(static_cast<size_t>(mx) * my);
  for (int j = 0; j < my; ++j)
    for (int i = 0; i < mx; ++i)
      g.z[static_cast<size_t>(j) * mx + i] =
          native.Height(std::min(g.x0 + i * o.cell, native.x0 + wx),
                        std::min(g.y0 + j * o.cell, native.y0 + wy));
  return g;
}

TriangleMesh GridMesh(const Grid& g, Vec3 origin) {
  TriangleMesh m;
  std::vector<int> index(g.z.size(), -1);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const double z = g.At(i, j);
      if (std::isnan(z)) continue;
      index[static_cast<size_t>(j) * g.nx + i] = static_cast<int>(m.vertices.size());
      m.vertices.push_back(Vec3{g.x0 + i * g.dx, g.y0 + j * g.dy, z} - origin);
    }
  for (int j = 0; j + 1 < g.ny; ++j)
    for (int i = 0; i + 1 < g.nx; ++i) {
      const int a = index[static_cast<size_t>(j) * g.nx + i];
      const int b = index[static_cast<size_t>(j) * g.nx + i + 1];
      const int c = index[static_cast<size_t>(j + 1) * g.nx + i + 1];
      const int d = index[static_cast<size_t>(j + 1) * g.nx + i];
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  return m;
}

Result<Ring> ReadPolygon(const std::string& path, const std::string& crs_wkt,
                         const std::string& field) {
  Init();
  Quiet quiet;
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, kVectorDrivers, nullptr,
                 nullptr)));
  if (!ds || ds->GetLayerCount() < 1)
    return Status::InvalidArgument(field + ": " + path +
                                   ": not a vector file this build reads (GeoJSON, shapefile or "
                                   "GeoPackage)" + Quiet::Last());
  OGRLayer* layer = ds->GetLayer(0);
  Ring ring;
  layer->ResetReading();
  for (std::unique_ptr<OGRFeature> f(layer->GetNextFeature()); f && ring.empty();
       f.reset(layer->GetNextFeature())) {
    const OGRGeometry* geom = f->GetGeometryRef();
    if (geom == nullptr) continue;
    const OGRPolygon* poly = nullptr;
    const OGRwkbGeometryType t = wkbFlatten(geom->getGeometryType());
    if (t == wkbPolygon) poly = geom->toPolygon();
    if (t == wkbMultiPolygon && geom->toMultiPolygon()->getNumGeometries() > 0)
      poly = geom->toMultiPolygon()->getGeometryRef(0);
    if (poly == nullptr || poly->getExteriorRing() == nullptr) continue;
    const OGRLinearRing* r = poly->getExteriorRing();
    for (int k = 0; k < r->getNumPoints(); ++k) ring.push_back({r->getX(k), r->getY(k)});
  }
  if (ring.size() > 1 && ring.front() == ring.back()) ring.pop_back();
  if (ring.size() < 3)
    return Status::InvalidArgument(field + ": " + path + ": no polygon with 3 or more corners "
                                   "in its first layer");
  for (const auto& p : ring)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]))
      return Status::InvalidArgument(field + ": " + path + ": a corner is not finite");
  // The file's CRS against the terrain's.
  const OGRSpatialReference* srs = layer->GetSpatialRef();
  if (srs != nullptr && !crs_wkt.empty()) {
    OGRSpatialReference terrain;
    terrain.importFromWkt(crs_wkt.c_str());
    if (srs->IsGeographic()) {
      bool lonlat = true;
      for (const auto& p : ring) lonlat &= std::abs(p[0]) <= 180 && std::abs(p[1]) <= 90;
      if (lonlat)
        return Status::InvalidArgument(
            field + ": " + path + ": the polygon is in longitude and latitude; give it in the "
            "terrain's CRS, " + CrsName(terrain) + " (ogr2ogr -t_srs)");
    } else if (!srs->IsSame(&terrain)) {
      return Status::InvalidArgument(field + ": " + path + ": the polygon's CRS, " +
                                     CrsName(*srs) + ", is not the terrain's, " +
                                     CrsName(terrain) + " (reproject it: ogr2ogr -t_srs)");
    }
  }
  if (!(RingArea(ring) > 0))
    return Status::InvalidArgument(field + ": " + path + ": the polygon has no area");
  return ring;
}

bool InsideRing(const Ring& r, double x, double y) {
  bool in = false;
  for (size_t a = 0, b = r.size() - 1; a < r.size(); b = a++) {
    const double xa = r[a][0], ya = r[a][1], xb = r[b][0], yb = r[b][1];
    if ((ya > y) != (yb > y) && x < (xb - xa) * (y - ya) / (yb - ya) + xa) in = !in;
  }
  return in;
}

double RingArea(const Ring& r) {
  double s = 0;
  for (size_t a = 0, b = r.size() - 1; a < r.size(); b = a++)
    s += (r[b][0] - r[a][0]) * (r[b][1] + r[a][1]);
  return std::abs(s) / 2;
}

long Raster::CellOf(double x, double y) const {
  const double fi = std::floor((x - x0) / dx + 0.5), fj = std::floor((y - y0) / dy + 0.5);
  if (!(fi >= 0 && fj >= 0 && fi < nx && fj < ny)) return -1;
  return static_cast<long>(fj) * nx + static_cast<long>(fi);
}

Raster RasterOn(const Grid& g) {
  Raster r;
  r.nx = g.nx;
  r.ny = g.ny;
  r.x0 = g.x0;
  r.y0 = g.y0;
  r.dx = g.dx;
  r.dy = g.dy;
  r.v.assign(static_cast<size_t>(g.nx) * g.ny, 0.0);
  return r;
}

Status WriteGeoTiff(const std::string& path, const Raster& r, const std::string& crs_wkt) {
  Init();
  Quiet quiet;
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (drv == nullptr) return Status::Internal("GDAL has no GTiff driver");
  const char* opts[] = {"COMPRESS=DEFLATE", nullptr};
  const std::string tmp = path + ".tmp";
  {
    std::unique_ptr<GDALDataset> ds(
        drv->Create(tmp.c_str(), r.nx, r.ny, 1, GDT_Float32, const_cast<char**>(opts)));
    if (!ds) return Status::IoError(tmp + ": cannot create" + Quiet::Last());
    double gt[6] = {r.x0 - r.dx / 2, r.dx, 0, r.y0 + (r.ny - 0.5) * r.dy, 0, -r.dy};
    ds->SetGeoTransform(gt);
    if (!crs_wkt.empty()) ds->SetProjection(crs_wkt.c_str());
    GDALRasterBand* band = ds->GetRasterBand(1);
    band->SetNoDataValue(kNoData);
    std::vector<float> row(r.nx);
    for (int top = 0; top < r.ny; ++top) {
      const int j = r.ny - 1 - top;
      for (int i = 0; i < r.nx; ++i) {
        const double v = r.v[static_cast<size_t>(j) * r.nx + i];
        row[i] = std::isnan(v) ? static_cast<float>(kNoData) : static_cast<float>(v);
      }
      if (band->RasterIO(GF_Write, 0, top, r.nx, 1, row.data(), r.nx, 1, GDT_Float32, 0, 0) !=
          CE_None)
        return Status::IoError(tmp + ": cannot write" + Quiet::Last());
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return Status::IoError(path + ": cannot rename into place");
  return Status::Ok();
}

namespace {

// A GeoJSON file of one layer with the CRS, written through a temporary file.
class GeoJsonOut {
 public:
  GeoJsonOut(const std::string& path, const std::string& crs_wkt, OGRwkbGeometryType type)
      : path_(path), tmp_(path + ".tmp.geojson") {
    Init();
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GeoJSON");
    if (drv == nullptr) return;
    std::remove(tmp_.c_str());
    ds_.reset(drv->Create(tmp_.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    if (!ds_) return;
    if (!crs_wkt.empty()) srs_.importFromWkt(crs_wkt.c_str());
    srs_.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    layer_ = ds_->CreateLayer("layer", crs_wkt.empty() ? nullptr : &srs_, type, nullptr);
  }
  OGRLayer* layer() { return layer_; }
  Status Close() {
    if (layer_ == nullptr) return Status::IoError(path_ + ": cannot create" + Quiet::Last());
    ds_.reset();
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
      return Status::IoError(path_ + ": cannot rename into place");
    return Status::Ok();
  }

 private:
  std::string path_, tmp_;
  std::unique_ptr<GDALDataset> ds_;
  OGRSpatialReference srs_;
  OGRLayer* layer_ = nullptr;
};

}  // namespace

Status WriteCellOutline(const std::string& path, const Raster& cells,
                        const std::vector<unsigned char>& keep, const std::string& crs_wkt,
                        const std::vector<std::pair<std::string, double>>& properties) {
  Quiet quiet;
  if (!OGRGeometryFactory::haveGEOS())
    return Status::Internal("GDAL was built without GEOS: no outline");
  // The union of the kept cells' squares.
  OGRMultiPolygon squares;
  for (int j = 0; j < cells.ny; ++j)
    for (int i = 0; i < cells.nx; ++i) {
      if (!keep[static_cast<size_t>(j) * cells.nx + i]) continue;
      const double x = cells.x0 + i * cells.dx, y = cells.y0 + j * cells.dy;
      const double hx = cells.dx / 2, hy = cells.dy / 2;
      auto ring = std::make_unique<OGRLinearRing>();
      ring->addPoint(x - hx, y - hy);
      ring->addPoint(x + hx, y - hy);
      ring->addPoint(x + hx, y + hy);
      ring->addPoint(x - hx, y + hy);
      ring->addPoint(x - hx, y - hy);
      auto poly = std::make_unique<OGRPolygon>();
      poly->addRingDirectly(ring.release());
      squares.addGeometryDirectly(poly.release());
    }
  GeoJsonOut out(path, crs_wkt, wkbMultiPolygon);
  if (out.layer() == nullptr) return out.Close();
  for (const auto& [name, v] : properties) {
    OGRFieldDefn fd(name.c_str(), OFTReal);
    out.layer()->CreateField(&fd);
  }
  OGRFeature f(out.layer()->GetLayerDefn());
  for (const auto& [name, v] : properties) f.SetField(name.c_str(), v);
  if (!squares.IsEmpty()) {
    std::unique_ptr<OGRGeometry> u(squares.UnionCascaded());
    if (u) f.SetGeometryDirectly(OGRGeometryFactory::forceToMultiPolygon(u.release()));
  }
  if (out.layer()->CreateFeature(&f) != OGRERR_NONE)
    return Status::IoError(path + ": cannot write the outline" + Quiet::Last());
  return out.Close();
}

Status WritePath(const std::string& path, const std::vector<std::array<double, 4>>& points,
                 const std::string& crs_wkt) {
  Quiet quiet;
  GeoJsonOut out(path, crs_wkt, wkbLineString25D);
  if (out.layer() == nullptr) return out.Close();
  OGRFieldDefn start("start_time_s", OFTReal), end("end_time_s", OFTReal);
  out.layer()->CreateField(&start);
  out.layer()->CreateField(&end);
  OGRFeature f(out.layer()->GetLayerDefn());
  OGRLineString line;
  for (const auto& p : points) line.addPoint(p[0], p[1], p[2]);
  if (!points.empty()) {
    f.SetField("start_time_s", points.front()[3]);
    f.SetField("end_time_s", points.back()[3]);
  }
  f.SetGeometry(&line);
  if (out.layer()->CreateFeature(&f) != OGRERR_NONE)
    return Status::IoError(path + ": cannot write the path" + Quiet::Last());
  return out.Close();
}

}  // namespace dem::terrain
