"""Terrain scenes (issue 21): the synthetic valley of examples/terrain (make_valley.py) on a
coarser grid, a release filled over its polygon and settled behind a gate, then running out.
The GIS outputs are read back with GDAL/OGR (python3-gdal): the rasters carry the terrain's CRS
and grid, the thickness raster holds the deposited mass, the flow-height maxima cover the
deposit, the outline and the path are where they should be. The same heights as an ESRI ASCII
grid give the same run; the scene and its files go through the service unchanged; bad terrain
input is refused naming the field.

Run: DEMSVC_BUILD=build python3 tests/service/terrain_test.py TerrainTest
"""
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from harness import SRC, WORKER  # noqa: E402
from service_test import ServiceCase  # noqa: E402

from osgeo import gdal, ogr, osr  # noqa: E402

gdal.UseExceptions()
ogr.UseExceptions()
MAKE = os.path.join(SRC, "examples", "terrain", "make_valley.py")
EXAMPLE = os.path.join(SRC, "examples", "terrain", "valley.json")
DENSITY = 2600.0
X0, Y0 = 500000.0, 5100000.0


def small_scene(dem="valley.tif"):
    """The example with 0.8 m boulders (114 of them) and 15 s of run."""
    with open(EXAMPLE) as f:
        s = json.load(f)
    s["templates"][0]["sphere"]["radius"] = 0.8
    s["walls"][0]["file"] = dem
    s["stages"]["run"]["time"] = 15
    s["stages"]["settle"]["max_time"] = 5
    s["outputs"]["snapshot_interval"] = 0
    return s


def raster(path):
    ds = gdal.Open(path)
    b = ds.GetRasterBand(1)
    nx, ny = ds.RasterXSize, ds.RasterYSize
    v = struct.unpack("<%df" % (nx * ny), b.ReadRaster(0, 0, nx, ny, buf_type=gdal.GDT_Float32))
    srs = osr.SpatialReference(wkt=ds.GetProjection())
    return {"nx": nx, "ny": ny, "gt": ds.GetGeoTransform(), "v": v, "nodata": b.GetNoDataValue(),
            "epsg": srs.GetAuthorityCode(None)}


class TerrainTest(ServiceCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="dem-terrain-")
        r = subprocess.run(["/usr/bin/python3", MAKE, cls.dir, "--cell", "4", "--asc"],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def run_scene(self, scene, name):
        path = os.path.join(self.dir, name + ".json")
        with open(path, "w") as f:
            json.dump(scene, f)
        out = os.path.join(self.dir, name)
        r = subprocess.run([WORKER, "run", path, "--out", out, "--threads", "1"],
                           capture_output=True, text=True, timeout=600)
        return r, out

    def test_a_release_runs_out_and_its_gis_outputs_read_back(self):
        r, out = self.run_scene(small_scene(), "tif")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        t = summary["terrain"]
        # The release: solid fraction x density x polygon area x depth, within half a body.
        body = DENSITY * 4 / 3 * math.pi * 0.8 ** 3
        target = 0.6 * DENSITY * 400 * 1.0
        self.assertEqual(summary["bodies"], round(target / body))
        removed = sum(x["mass_kg"] for x in summary.get("removed", []))
        # The thickness raster on the DEM's own grid and CRS holds the deposited mass.
        dem = raster(os.path.join(self.dir, "valley.tif"))
        th = raster(os.path.join(out, "deposit_thickness.tif"))
        self.assertEqual(th["epsg"], "32632")
        self.assertEqual((th["nx"], th["ny"]), (dem["nx"], dem["ny"]))
        for a, b in zip(th["gt"], dem["gt"]):
            self.assertAlmostEqual(a, b, delta=1e-6)
        cell = th["gt"][1] * -th["gt"][5]
        mass = sum(v for v in th["v"] if v != th["nodata"]) * cell * DENSITY
        self.assertAlmostEqual(mass, t["terrain_deposited_mass_kg"],
                               delta=1e-6 * t["terrain_deposited_mass_kg"])
        self.assertAlmostEqual(t["terrain_deposited_mass_kg"] + t["terrain_mass_off_raster_kg"]
                               + removed, summary["bodies"] * body, delta=1e-6 * target)
        # The largest flow height over each cell covers the deposit left there; speeds >= 0.
        hmax = raster(os.path.join(out, "max_flow_height.tif"))
        vmax = raster(os.path.join(out, "max_speed.tif"))
        for h, d in zip(hmax["v"], th["v"]):
            self.assertGreaterEqual(h, d - 1e-6)
        self.assertGreater(max(vmax["v"]), 1.0)  # it flowed
        self.assertGreater(t["terrain_max_speed_m_s"], 1.0)
        # Where it went: the deposit lies downslope of the release (x' 180-200 m), the path
        # starts over the release and falls.
        ds = ogr.Open(os.path.join(out, "deposit_outline.geojson"))
        layer = ds.GetLayer(0)
        self.assertEqual(layer.GetSpatialRef().GetAuthorityCode(None), "32632")
        feat = layer.GetNextFeature()
        geom = feat.GetGeometryRef()
        self.assertAlmostEqual(geom.GetArea(), t["terrain_deposit_area_m2"], delta=1e-6)
        self.assertLess(geom.Centroid().GetX() - X0, 180)
        pds = ogr.Open(os.path.join(out, "runout_path.geojson"))
        player = pds.GetLayer(0)
        pfeat = player.GetNextFeature()  # (kept: the geometry is the feature's)
        path = pfeat.GetGeometryRef()
        first, last = path.GetPoint(0), path.GetPoint(path.GetPointCount() - 1)
        self.assertTrue(180 <= first[0] - X0 <= 200 and 50 <= first[1] - Y0 <= 70, first)
        self.assertAlmostEqual(first[2] - last[2], t["com_drop_m"], delta=1e-6)
        self.assertGreater(t["com_drop_m"], 5)
        self.assertGreater(t["com_travel_m"], 10)

    def test_the_same_heights_as_an_esri_ascii_grid_give_the_same_run(self):
        r1, out1 = self.run_scene(small_scene("valley.tif"), "tif2")
        r2, out2 = self.run_scene(small_scene("valley.asc"), "asc")
        self.assertEqual(r1.returncode, 0, r1.stderr)
        self.assertEqual(r2.returncode, 0, r2.stderr)
        with open(os.path.join(out1, "summary.json")) as f1, open(os.path.join(out2, "summary.json")) as f2:
            a, b = json.load(f1), json.load(f2)
        self.assertEqual(a["steps"], b["steps"])
        self.assertEqual(a["final_kinetic_energy_J"], b["final_kinetic_energy_J"])
        self.assertEqual(a["terrain"], b["terrain"])
        self.assertEqual(raster(os.path.join(out2, "max_speed.tif"))["epsg"], "32632")

    def test_a_run_stopped_and_carried_on_writes_the_same_gis_outputs(self):
        scene = small_scene()
        scene["templates"][0]["sphere"]["radius"] = 0.5  # 458 boulders, a few seconds
        scene["stages"]["run"]["time"] = 40
        scene["outputs"]["progress_interval"] = 0.2
        whole_r, whole = self.run_scene(scene, "whole")
        self.assertEqual(whole_r.returncode, 0, whole_r.stderr)
        path = os.path.join(self.dir, "stopped.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        out = os.path.join(self.dir, "stopped")
        # Stopped (SIGINT) in the run stage, then the same command again.
        import signal
        import time
        p = subprocess.Popen([WORKER, "run", path, "--out", out, "--threads", "1"],
                             stderr=subprocess.PIPE, text=True)
        started = time.time()
        for line in p.stderr:
            if line.startswith("[run] t=") or time.time() - started > 60:
                p.send_signal(signal.SIGINT)
                break
        p.communicate(timeout=120)
        self.assertEqual(p.returncode, 1, "expected an interrupted run")
        again = subprocess.run([WORKER, "run", path, "--out", out, "--threads", "1"],
                               capture_output=True, text=True, timeout=600)
        self.assertEqual(again.returncode, 0, again.stderr)
        self.assertIn("resumed from the point", again.stderr + again.stdout)
        for name in ("deposit_thickness.tif", "max_flow_height.tif", "max_speed.tif"):
            self.assertEqual(raster(os.path.join(out, name))["v"],
                             raster(os.path.join(whole, name))["v"], name)
        with open(os.path.join(out, "summary.json")) as a, open(os.path.join(whole, "summary.json")) as b:
            self.assertEqual(json.load(a)["terrain"], json.load(b)["terrain"])

    def test_bad_terrain_input_is_refused_naming_the_field(self):
        def refused(scene, name, text):
            r, _ = self.run_scene(scene, name)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn(text, r.stderr)
        # A DEM in longitude and latitude.
        geo = os.path.join(self.dir, "geo.tif")
        gdal.Translate(geo, os.path.join(self.dir, "valley.tif"), outputSRS="EPSG:4326",
                       outputBounds=[10.9, 46.1, 11.0, 46.0])
        s = small_scene("geo.tif")
        refused(s, "geo", "walls[0].file: the raster's CRS, WGS 84 (EPSG:4326), is geographic")
        # A window off the raster.
        s = small_scene()
        s["walls"][0]["window"] = [0, 0, 10, 10]
        refused(s, "window", "walls[0].file.window: 0 x 0 nodes of the raster inside")
        # A release polygon in longitude and latitude, and one off the terrain.
        for name, ring, text in (
                ("lonlat", [[10.9, 46.0], [10.91, 46.0], [10.91, 46.01]], "longitude and latitude"),
                ("off", [[X0 + 1000, Y0], [X0 + 1020, Y0], [X0 + 1020, Y0 + 20]],
                 "does not lie on the terrain")):
            poly = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
                    "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]}}]}
            if name == "off":
                poly["crs"] = {"type": "name",
                               "properties": {"name": "urn:ogc:def:crs:EPSG::32632"}}
            with open(os.path.join(self.dir, name + ".geojson"), "w") as f:
                json.dump(poly, f)
            s = small_scene()
            s["insertion"][0]["release"]["polygon"] = name + ".geojson"
            refused(s, name, "insertion[0].release.polygon")
            refused(s, name + "b", text)
        # Not a raster at all.
        with open(os.path.join(self.dir, "junk.tif"), "w") as f:
            f.write("not a raster")
        refused(small_scene("junk.tif"), "junk", "junk.tif: not a raster this build reads")
        # A VRT (which can name any file on the worker's machine) is not opened.
        gdal.Translate(os.path.join(self.dir, "valley.vrt"), os.path.join(self.dir, "valley.tif"),
                       format="VRT")
        refused(small_scene("valley.vrt"), "vrt", "valley.vrt: not a raster this build reads")

    def test_a_terrain_scene_through_the_service(self):
        s = self.make("terrainsvc")
        s.start_demd()
        s.start_worker("w1")
        path = os.path.join(self.dir, "svc.json")
        with open(path, "w") as f:
            json.dump(small_scene(), f)
        sub = s.demctl_json("submit-scene", path)
        self.assertEqual(sorted(f["path"] for f in sub["spec"]["scene"]["files"]),
                         ["release.geojson", "valley.tif"])
        w = s.demctl("watch", sub["id"], timeout=600)
        self.assertEqual(w.returncode, 0, w.stdout + w.stderr)
        res = s.demctl_json("results", sub["id"])
        sc = res["result"]["scalars"]
        r, out = self.run_scene(small_scene(), "offline")
        with open(os.path.join(out, "summary.json")) as f:
            want = json.load(f)
        self.assertEqual(sc["steps"], want["steps"])
        for k, v in want["terrain"].items():
            self.assertAlmostEqual(sc[k], v, delta=1e-9 * max(1.0, abs(v)), msg=k)
        names = {a["name"] for a in res["artifacts"]}
        self.assertTrue({"deposit_thickness.tif", "max_flow_height.tif", "max_speed.tif",
                         "deposit_outline.geojson", "runout_path.geojson"} <= names, names)
        # An ESRI ASCII grid goes with its .prj (which the scene does not name), so the
        # outputs keep the CRS.
        asc = os.path.join(self.dir, "svc_asc.json")
        with open(asc, "w") as f:
            json.dump(small_scene("valley.asc"), f)
        sub = s.demctl_json("submit-scene", asc)
        self.assertEqual(sorted(f["path"] for f in sub["spec"]["scene"]["files"]),
                         ["release.geojson", "valley.asc", "valley.prj"])
        w = s.demctl("watch", sub["id"], timeout=600)
        self.assertEqual(w.returncode, 0, w.stdout + w.stderr)
        got = os.path.join(self.dir, "fetched_asc")
        f = s.demctl("fetch", sub["id"], "--out", got, "--name", "max_speed.tif")
        self.assertEqual(f.returncode, 0, f.stderr)
        self.assertEqual(raster(os.path.join(got, "max_speed.tif"))["epsg"], "32632")


if __name__ == "__main__":
    unittest.main()
