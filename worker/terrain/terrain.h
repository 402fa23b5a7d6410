// Terrain for scenes (issue 21): a digital elevation model read with GDAL, clipped and
// resampled, meshed into the engine's frame; release polygons read with OGR; and the outputs a
// GIS user opens directly (GeoTIFF rasters, GeoJSON with the terrain's CRS).
//
// Frames: the terrain's coordinate reference system (CRS) must be projected, in metres (a
// geographic one, in degrees, is refused: reproject with gdalwarp -t_srs). The engine works in
// local metres: engine (x, y, z) = CRS (easting, northing, elevation) minus the scene's origin.
#ifndef DEMSVC_WORKER_TERRAIN_TERRAIN_H_
#define DEMSVC_WORKER_TERRAIN_TERRAIN_H_

#include <array>
#include <string>
#include <vector>

#include "model/status.h"
#include "worker/engine/vec3.h"
#include "worker/engine/wall.h"

namespace dem::terrain {

// A north-up grid of elevations: node (i, j) at x = x0 + i dx, y = y0 + j dy (j = 0 the
// southern row; a raster's pixel centres), z[j * nx + i] in m (NaN: no data).
struct Grid {
  int nx = 0, ny = 0;
  double x0 = 0, y0 = 0, dx = 0, dy = 0;
  std::vector<double> z;
  std::string crs_wkt;  // "" when the file states none
  double At(int i, int j) const { return z[static_cast<size_t>(j) * nx + i]; }
  // Bilinear between the nodes around (x, y); NaN outside the grid or next to no data.
  double Height(double x, double y) const;
};

struct ReadOptions {
  bool has_window = false;
  double window[4] = {0, 0, 0, 0};  // xmin, ymin, xmax, ymax in the CRS: nodes inside are kept
  double cell = 0;                  // > 0: resampled (bilinear) to nodes this far apart, m
};

// Reads band 1 of a GeoTIFF or ESRI ASCII grid (GDAL's GTiff, COG and AAIGrid drivers only:
// no format that names other files, such as VRT, which could read any file). Refused, naming
// `field`: a file GDAL cannot open, a rotated raster, a geographic or non-metre CRS, a window
// with fewer than 2 x 2 nodes, more than 2.5e7 nodes read or 4e6 nodes meshed.
Result<Grid> ReadGrid(const std::string& path, const ReadOptions& o, const std::string& field);

// Two triangles per grid cell (none where a corner has no data), counter-clockwise seen from
// above, in the engine's frame (CRS minus `origin`), welded at the nodes.
TriangleMesh GridMesh(const Grid& g, Vec3 origin);

// A polygon's outer ring (CRS coordinates, not closed: the last point is not the first).
using Ring = std::vector<std::array<double, 2>>;
// The first polygon of the first layer of a GeoJSON, shapefile or GeoPackage file.
// A file stating another projected CRS than `crs_wkt` is refused; one in longitude/latitude
// (GeoJSON's default) whose coordinates lie outside it is taken as in the terrain's CRS.
Result<Ring> ReadPolygon(const std::string& path, const std::string& crs_wkt,
                         const std::string& field);
bool InsideRing(const Ring& r, double x, double y);
double RingArea(const Ring& r);  // m^2, > 0

// A raster of cells centred on a grid's nodes (the DEM's own georeferencing).
struct Raster {
  int nx = 0, ny = 0;
  double x0 = 0, y0 = 0, dx = 0, dy = 0;  // centre of cell (0, 0), the south-west one
  std::vector<double> v;                  // [j * nx + i], NaN = no data
  // The cell holding (x, y), or -1.
  long CellOf(double x, double y) const;
};
Raster RasterOn(const Grid& g);  // zeros

// Float32 GeoTIFF (deflate), no-data -9999 for NaN cells, north-up, with the CRS.
Status WriteGeoTiff(const std::string& path, const Raster& r, const std::string& crs_wkt);

// GeoJSON with the CRS stated ("crs" member, as GDAL writes it): the outline of the cells of
// `cells` where `keep` holds (their union, holes included) with `properties`, and a path.
Status WriteCellOutline(const std::string& path, const Raster& cells,
                        const std::vector<unsigned char>& keep, const std::string& crs_wkt,
                        const std::vector<std::pair<std::string, double>>& properties);
Status WritePath(const std::string& path, const std::vector<std::array<double, 4>>& points,
                 const std::string& crs_wkt);  // (x, y, z, t) per point

}  // namespace dem::terrain

#endif  // DEMSVC_WORKER_TERRAIN_TERRAIN_H_
