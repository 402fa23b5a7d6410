"""Reports (issue 6): demctl report on a tiny sweep, opened in headless Chromium (Debian's
chromium): every figure renders with a non-empty box, a screenshot is taken, no request
leaves the machine; demctl plot writes well-formed SVG.

Run: DEMSVC_BUILD=build /usr/bin/python3 tests/service/report_test.py
"""
import json
import os
import re
import shutil
import subprocess
import sys
import unittest
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(__file__))
from harness import CHEAP  # noqa: E402
from service_test import ServiceCase  # noqa: E402

CHROMIUM = shutil.which("chromium")
# The flags, plus a proxy that goes nowhere so that not even the browser's own
# background chatter (update checks, spelling dictionaries) can leave the machine.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-background-networking", "--proxy-server=127.0.0.1:9"]


class ReportTest(ServiceCase):
    @unittest.skipIf(CHROMIUM is None, "Debian's chromium is not installed")
    def test_sweep_report_renders_every_figure_offline(self):
        s = self.make("report", demd_args=["--local-workers", "2"])
        s.start_demd()
        sid = s.demctl_json("sweep", "--slopes", "30,60", "--stones", "0,50", "--name",
                            "report test", *CHEAP)["id"]
        self.assertEqual(s.demctl("watch", sid, timeout=300).returncode, 0)
        out = os.path.join(s.dir, "report")
        r = s.demctl("report", sid, "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        html_path = os.path.join(out, "report.html")
        html = open(html_path).read()
        # Self-contained: no URL but the SVG namespace.
        urls = set(re.findall(r"https?://[^\s\"'<>)]+", html)) - {"http://www.w3.org/2000/svg"}
        self.assertEqual(urls, set())
        for text in ["Deposit characteristics", "quadratic fits", "Trends", "outlines",
                     "Reproducing every number", "packing seed", "paper γ +x / −x"]:
            self.assertIn(text, html)

        netlog = os.path.join(s.dir, "netlog.json")
        dom = subprocess.run([CHROMIUM] + FLAGS + ["--log-net-log=" + netlog, "--dump-dom",
                                                   "file://" + html_path],
                             capture_output=True, text=True, timeout=120).stdout
        m = re.search(r'id="render-check">charts: (\d+), empty: (\d+)<', dom)
        self.assertIsNotNone(m, "the render check did not run")
        charts, empty = int(m.group(1)), int(m.group(2))
        # 8 scalar figures, 4 angle figures (fits, against slope, each flank), 2 plan views, per
        # case 4 time/band figures and a force PDF per pair type in contact at the end (from
        # its force_pdf.csv).
        expected = 8 + 4 + 2
        for c in s.demctl_json("list", "--sweep", sid)["cases"]:
            pdfs = os.path.join(s.dir, "pdf-" + c["id"])
            self.assertEqual(s.demctl("fetch", c["id"], "--out", pdfs, "--name",
                                      "force_pdf.csv").returncode, 0)
            with open(os.path.join(pdfs, "force_pdf.csv")) as f:
                pairs = {line.split(",")[0] for line in f.read().splitlines()[1:]}
            expected += 4 + len(pairs)
        self.assertEqual(charts, expected)
        self.assertEqual(empty, 0)
        with open(netlog) as f:
            log = json.load(f)
        # Requests the page started (the browser's own have initiator "not an origin").
        start = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
        by_page = {e["params"].get("url", "") for e in log["events"]
                   if e["type"] == start and e["params"].get("initiator") != "not an origin"}
        self.assertEqual({u for u in by_page if u and not u.startswith(("file:", "data:"))}, set())

        shot = os.path.join(s.dir, "report.png")
        subprocess.run([CHROMIUM] + FLAGS + ["--window-size=1280,4000", "--screenshot=" + shot,
                                             "file://" + html_path],
                       capture_output=True, timeout=120)
        self.assertGreater(os.path.getsize(shot), 50000)

        cases = s.demctl_json("list", "--sweep", sid)["cases"]
        for what in ["outline", "mass", "energy", "bands", "forces", "pdf"]:
            svg = os.path.join(s.dir, what + ".svg")
            r = s.demctl("plot", cases[0]["id"], "--what", what, "--out", svg)
            self.assertEqual(r.returncode, 0, r.stderr)
            root = ET.parse(svg).getroot()
            self.assertTrue(root.tag.endswith("svg"))
            self.assertGreater(len(root.findall(".//{http://www.w3.org/2000/svg}path")), 1, what)
        self.assertEqual(s.demctl("plot", cases[0]["id"], "--what", "nonsense", "--out",
                                  "x.svg").returncode, 2)

        # The case's files: top and side views coloured by group, and one ParaView file
        # (snapshots.pvd) that brings in every particle snapshot and the walls over time.
        files = os.path.join(s.dir, "files")
        self.assertEqual(s.demctl("fetch", cases[0]["id"], "--out", files).returncode, 0)
        for view in ["deposit_top.svg", "deposit_side.svg"]:
            root = ET.parse(os.path.join(files, view)).getroot()
            fills = {c.get("fill") for c in root.iter("{http://www.w3.org/2000/svg}circle")}
            self.assertGreaterEqual(len(fills), 2, view)  # fine and coarse differ
        pvd = ET.parse(os.path.join(files, "snapshots.pvd")).getroot()
        datasets = pvd.findall(".//DataSet")
        self.assertGreaterEqual(len(datasets), 4)
        parts = {}
        for d in datasets:
            path = os.path.join(files, d.get("file"))
            self.assertTrue(os.path.exists(path), d.get("file"))
            parts.setdefault(d.get("part"), []).append(path)
        particles = ET.parse(parts["0"][-1]).getroot()
        names = {a.get("Name") for a in particles.iter("DataArray")}
        for n in ["velocity", "group", "orientation", "radius"]:
            self.assertIn(n, names)
        walls = ET.parse(parts["1"][0]).getroot().find(".//Piece")
        self.assertGreater(int(walls.get("NumberOfPolys")), 5)  # chute, box, plate


if __name__ == "__main__":
    unittest.main(verbosity=2)
