#!/usr/bin/python3
"""Writes a synthetic valley as a GeoTIFF (valley.tif) and a release area on its slope as
GeoJSON (release.geojson), both in UTM zone 32N (EPSG:32632), for examples/terrain/valley.json.

The valley drains towards -x: a 35 degree slope above x' = 140 m, a 5.7 degree track down to
x' = 60 m, a 1.7 degree fan below; across it a V of 0.25 (14 degrees) about y' = 60 m
(x', y' from the south-west corner at easting 500000, northing 5100000). The release is the
square x' 180-200 m, y' 50-70 m on the steep slope.

usage: make_valley.py [OUT_DIR] [--cell M] [--asc]
  --cell M   node spacing, m (default 2)
  --asc      also write valley.asc (ESRI ASCII grid, with valley.prj) of the same heights
"""
import json
import math
import os
import sys

from osgeo import gdal, osr

gdal.UseExceptions()
X0, Y0 = 500000.0, 5100000.0
LENGTH, WIDTH = 240.0, 120.0
RELEASE = [(180, 50), (200, 50), (200, 70), (180, 70)]


def elevation(xl, yl):
    if xl >= 140:
        z = 10 + (xl - 140) * math.tan(math.radians(35))
    elif xl >= 60:
        z = 2 + (xl - 60) * 0.1
    else:
        z = 2 + (xl - 60) * 0.03
    return 100 + z + 0.25 * abs(yl - 60)


def main(argv):
    out, cell, asc = ".", 2.0, False
    args = list(argv)
    while args:
        a = args.pop(0)
        if a == "--cell":
            cell = float(args.pop(0))
        elif a == "--asc":
            asc = True
        elif a.startswith("-"):
            sys.exit(__doc__)
        else:
            out = a
    os.makedirs(out, exist_ok=True)
    nx, ny = int(round(LENGTH / cell)) + 1, int(round(WIDTH / cell)) + 1
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32632)
    # Pixel centres on the nodes: the raster's corner half a cell beyond the first node.
    ds = gdal.GetDriverByName("GTiff").Create(os.path.join(out, "valley.tif"), nx, ny, 1,
                                              gdal.GDT_Float32)
    ds.SetGeoTransform((X0 - cell / 2, cell, 0, Y0 + (ny - 1) * cell + cell / 2, 0, -cell))
    ds.SetProjection(srs.ExportToWkt())
    band = ds.GetRasterBand(1)
    band.SetNoDataValue(-9999)
    rows = []
    for r in range(ny):
        yl = (ny - 1 - r) * cell
        rows.append([elevation(c * cell, yl) for c in range(nx)])
    import struct
    band.WriteRaster(0, 0, nx, ny, struct.pack("<%df" % (nx * ny), *[v for row in rows for v in row]),
                     buf_type=gdal.GDT_Float32)
    ds.FlushCache()
    ds = None
    if asc:
        gdal.Translate(os.path.join(out, "valley.asc"), os.path.join(out, "valley.tif"),
                       format="AAIGrid")
    aux = os.path.join(out, "valley.asc.aux.xml")
    if os.path.exists(aux):
        os.remove(aux)
    ring = [[X0 + x, Y0 + y] for x, y in RELEASE] + [[X0 + RELEASE[0][0], Y0 + RELEASE[0][1]]]
    release = {
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32632"}},
        "features": [{"type": "Feature", "properties": {"name": "release"},
                      "geometry": {"type": "Polygon", "coordinates": [ring]}}],
    }
    with open(os.path.join(out, "release.geojson"), "w") as f:
        json.dump(release, f, indent=1)
    print("wrote %s/valley.tif (%d x %d nodes, %g m)%s and release.geojson"
          % (out, nx, ny, cell, " and valley.asc" if asc else ""))


if __name__ == "__main__":
    main(sys.argv[1:])
