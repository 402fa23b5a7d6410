"""The user's own scenes through the service (issue 21): demctl submit-scene and the Python
client send a scene with the mesh it names; demd checks it with the worker's parser, keeps its
file once per sweep and hands it to the worker that leases the case; the worker runs exactly
what `dem-worker run` runs offline; a scene sweep's cases are the combinations of its fields,
its statistics grouped by the fields that are not replicates.

Run: DEMSVC_BUILD=build python3 tests/service/scene_test.py SceneServiceTest
"""
import hashlib
import json
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402
from harness import BUILD, WORKER, wait_for  # noqa: E402
from service_test import ServiceCase  # noqa: E402

PYDIR = os.path.join(BUILD, "python")
sys.path.insert(0, PYDIR)
import demsvc  # noqa: E402

# A tetrahedron of unit edges (scaled to 3 cm by the scene).
TET = """solid tet
 facet normal 0 0 0
  outer loop
   vertex 0 0 0
   vertex 1 0 0
   vertex 0 1 0
  endloop
 endfacet
 facet normal 0 0 0
  outer loop
   vertex 0 0 0
   vertex 0 1 0
   vertex 0 0 1
  endloop
 endfacet
 facet normal 0 0 0
  outer loop
   vertex 0 0 0
   vertex 0 0 1
   vertex 1 0 0
  endloop
 endfacet
 facet normal 0 0 0
  outer loop
   vertex 1 0 0
   vertex 0 0 1
   vertex 0 1 0
  endloop
 endfacet
endsolid tet
"""

# 60 balls dropped beside the tetrahedron: about 1100 steps, well under a second.
SCENE = {
    "description": "balls dropped onto a floor beside a tetrahedron",
    "simulation": {"gravity": [0, 0, -9.81], "rayleigh_fraction": 0.2},
    "materials": [{"name": "grain", "density": 2500, "shear_modulus": 1e6,
                   "poisson_ratio": 0.25}],
    "default_interaction": {"restitution": 0.5, "sliding_friction": 0.5},
    "templates": [{"name": "ball", "material": "grain", "sphere": {"radius": 0.004}}],
    "walls": [
        {"name": "floor", "type": "plane", "material": "grain", "point": [0, 0, 0],
         "normal": [0, 0, 1]},
        {"name": "tet", "type": "mesh", "material": "grain", "stl": "meshes/tet.stl",
         "scale": 0.03},
    ],
    "insertion": [{"name": "drop", "template": "ball", "count": 60, "seed": 3,
                   "region": {"lo": [-0.05, -0.05, 0.05], "hi": [0.05, 0.05, 0.1]}}],
    "stages": {"run": {"time": 0.15}},
    "outputs": {"timeseries_interval": 0.01, "snapshot_interval": 0.05},
}


def write_scene(folder, scene):
    os.makedirs(os.path.join(folder, "meshes"), exist_ok=True)
    with open(os.path.join(folder, "meshes", "tet.stl"), "w") as f:
        f.write(TET)
    path = os.path.join(folder, "scene.json")
    with open(path, "w") as f:
        json.dump(scene, f, indent=2)
    return path


def offline_summary(folder, scene, name):
    """summary.json of `dem-worker run` on the scene, one thread (as the service's workers)."""
    path = write_scene(os.path.join(folder, name), scene)
    out = os.path.join(folder, name, "out")
    r = subprocess.run([WORKER, "run", path, "--out", out, "--threads", "1"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


class SceneServiceTest(ServiceCase):
    def test_a_scene_with_its_mesh_runs_as_offline(self):
        s = self.make("scene")
        s.start_demd()
        s.start_worker("w1")
        path = write_scene(os.path.join(s.dir, "mine"), SCENE)
        sub = s.demctl_json("submit-scene", path, "--name", "drop test")
        cid = sub["id"]
        self.assertEqual(sub["spec"]["scene"]["name"], "drop test")
        w = s.demctl("watch", cid, timeout=120)
        self.assertEqual(w.returncode, 0, w.stdout + w.stderr)
        res = s.demctl_json("results", cid)
        sc = res["result"]["scalars"]
        want = offline_summary(s.dir, SCENE, "offline")
        # The same engine on the same scene and mesh: the same run, bit for bit.
        self.assertEqual(sc["steps"], want["steps"])
        self.assertEqual(sc["final_kinetic_energy_J"], want["final_kinetic_energy_J"])
        tet = [w for w in want["wall_loads"] if w["wall"] == "tet"][0]
        # (summary.json writes loads to 10 digits)
        self.assertAlmostEqual(sc["wall_tet_peak_force_N"], tet["peak_force_N"],
                               delta=1e-9 * tet["peak_force_N"])
        self.assertGreater(tet["peak_force_N"], 0)  # the mesh was there and was hit
        self.assertEqual(res["result"]["stop_reason"], "end_time")
        self.assertIn("steps", res["result"]["definitions"])
        # The case's files: the scene as it ran among them; the mesh is listed by name, size
        # and digest only.
        names = {a["name"] for a in res["artifacts"]}
        self.assertTrue({"scene.json", "summary.json", "timeseries.csv"} <= names, names)
        fetched = os.path.join(s.dir, "fetched")
        f = s.demctl("fetch", cid, "--out", fetched, "--name", "scene.json")
        self.assertEqual(f.returncode, 0, f.stderr)
        with open(os.path.join(fetched, "scene.json")) as fh, open(path) as orig:
            self.assertEqual(fh.read(), orig.read())
        files = res["case"]["spec"]["scene"]["files"]
        self.assertEqual(len(files), 1)
        self.assertEqual(files[0]["path"], "meshes/tet.stl")
        self.assertEqual(files[0]["data"], "")
        self.assertEqual(int(files[0]["size_bytes"]), len(TET))
        self.assertEqual(files[0]["sha256"], hashlib.sha256(TET.encode()).hexdigest())
        text = s.demctl("results", cid)
        self.assertIn("wall_tet_peak_force_N", text.stdout)
        listing = s.demctl("list")
        self.assertIn('scene "drop test" (1 file)', listing.stdout)

    def test_a_scene_sweep_runs_every_combination_and_groups_its_statistics(self):
        s = self.make("scenesweep", demd_args=["--local-workers", "2"])
        s.start_demd()
        path = write_scene(os.path.join(s.dir, "mine"), SCENE)
        sub = s.demctl_json("submit-scene", path,
                            "--vary", "default_interaction.sliding_friction=0.2,0.8",
                            "--replicate", "insertion[0].seed=1,2")
        sid = sub["id"]
        self.assertEqual(len(sub["case_ids"]), 4)
        w = s.demctl("watch", sid, timeout=180)
        self.assertEqual(w.returncode, 0, w.stdout + w.stderr)
        res = s.demctl_json("results", sid)
        cases = res["cases"]
        self.assertEqual([c["case"]["spec"]["replicate"] for c in cases], [0, 1, 0, 1])
        values = [c["case"]["spec"]["scene"]["values"] for c in cases]
        self.assertEqual(values[3], {"default_interaction.sliding_friction": "0.8",
                                     "insertion[0].seed": "2"})
        # The last case is the scene with those two fields set, run offline.
        edited = json.loads(json.dumps(SCENE))
        edited["default_interaction"]["sliding_friction"] = 0.8
        edited["insertion"][0]["seed"] = 2
        want = offline_summary(s.dir, edited, "offline")
        self.assertEqual(cases[3]["result"]["scalars"]["steps"], want["steps"])
        self.assertEqual(cases[3]["result"]["scalars"]["final_kinetic_energy_J"],
                         want["final_kinetic_energy_J"])
        # Grouped by friction, pooled over the seeds.
        groups = res["stats"]["groups"]
        self.assertEqual(len(groups), 2)
        self.assertEqual(groups[1]["values"], {"default_interaction.sliding_friction": "0.8"})
        self.assertEqual(groups[1]["replicates"], 2)
        ke = [c["result"]["scalars"]["final_kinetic_energy_J"] for c in cases[2:]]
        self.assertAlmostEqual(groups[1]["mean"]["final_kinetic_energy_J"], sum(ke) / 2,
                               delta=1e-15)
        csv = s.demctl("results", sid, "--csv").stdout.splitlines()
        self.assertEqual(len(csv), 5)
        self.assertIn("default_interaction.sliding_friction", csv[0])
        rep = s.demctl("report", sid, "--out", os.path.join(s.dir, "report"))
        self.assertEqual(rep.returncode, 0, rep.stderr)
        with open(os.path.join(s.dir, "report", "report.html")) as f:
            html = f.read()
        self.assertIn("Scene sweep " + sid, html)
        self.assertIn("default_interaction.sliding_friction = 0.8 (n = 2)", html)
        self.assertIn("final_kinetic_energy_J against default_interaction.sliding_friction",
                      html)
        self.assertNotIn("runout", html)  # not the flume's report
        # The mesh was stored once (with the first case): each case is shown with its name and
        # digest only, and every case found its bytes at lease (all four ran).
        for c in cases:
            self.assertEqual(c["case"]["spec"]["scene"]["files"][0]["data"], "")
            self.assertEqual(c["case"]["spec"]["scene"]["files"][0]["sha256"],
                             hashlib.sha256(TET.encode()).hexdigest())

    def test_bad_scenes_are_refused_naming_the_field(self):
        s = self.make("scenebad")
        s.start_demd()
        folder = os.path.join(s.dir, "bad")
        bad = json.loads(json.dumps(SCENE))
        bad["insertion"][0]["count"] = 0
        r = s.demctl("submit-scene", write_scene(folder, bad))
        self.assertEqual(r.returncode, 6, r.stderr)
        self.assertIn("spec.scene.scene_json: insertion[0].count", r.stderr)
        r = s.demctl("submit-scene", write_scene(folder, SCENE), "--vary",
                     "default_interaction.sliding_friction=0.3,-2")
        self.assertEqual(r.returncode, 6, r.stderr)
        self.assertIn("with default_interaction.sliding_friction = -2", r.stderr)
        r = s.demctl("submit-scene", write_scene(folder, SCENE), "--vary", "walls[9].stl=x")
        self.assertEqual(r.returncode, 6, r.stderr)
        self.assertIn("spec.vary[0].field", r.stderr)
        up = json.loads(json.dumps(SCENE))
        up["walls"][1]["stl"] = "../tet.stl"
        r = s.demctl("submit-scene", write_scene(folder, up))
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("leaves the scene's folder", r.stderr)
        # Through the API directly: files the scene does not name, paths out of the folder,
        # the flume's fields.
        # (The stubs the Python client was built with.)
        import grpc
        from dem.v1 import case_pb2, job_service_pb2, job_service_pb2_grpc
        stub = job_service_pb2_grpc.JobServiceStub(s.channel())

        def refused(spec, field):
            with self.assertRaises(grpc.RpcError) as e:
                stub.SubmitCase(job_service_pb2.SubmitCaseRequest(spec=spec), timeout=30)
            self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
            self.assertIn(field, e.exception.details())

        def spec(scene, files):
            c = case_pb2.CaseSpec()
            c.scene.scene_json = json.dumps(scene)
            for p, d in files.items():
                c.scene.files.add(path=p, data=d)
            return c
        refused(spec(SCENE, {}), "walls[1].stl names \"meshes/tet.stl\", which is not attached")
        refused(spec(SCENE, {"meshes/tet.stl": b"x", "other.txt": b"y"}),
                "spec.scene.files[1].path = \"other.txt\" is not named")
        refused(spec(up, {"../tet.stl": b"x"}), "spec.scene.files[0].path = \"../tet.stl\"")
        c = spec(SCENE, {"meshes/tet.stl": TET.encode()})
        c.slope_deg = 45
        refused(c, "spec.slope_deg is a flume case's")
        # SubmitScene: the same rules, messages naming the request's own fields.
        with self.assertRaises(grpc.RpcError) as e:
            stub.SubmitScene(job_service_pb2.SubmitSceneRequest(
                scene=spec(SCENE, {"meshes/tet.stl": b"x", "other.txt": b"y"}).scene), timeout=30)
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertTrue(e.exception.details().startswith(
            "scene.files[1].path = \"other.txt\" is not named"), e.exception.details())
        ok = stub.SubmitScene(job_service_pb2.SubmitSceneRequest(
            scene=spec(SCENE, {"meshes/tet.stl": TET.encode()}).scene, idempotency_key="k1"),
            timeout=30)
        self.assertTrue(ok.case.id.startswith("c-"))
        self.assertTrue(ok.case.spec.HasField("scene"))
        again = stub.SubmitScene(job_service_pb2.SubmitSceneRequest(
            scene=spec(SCENE, {"meshes/tet.stl": TET.encode()}).scene, idempotency_key="k1"),
            timeout=30)
        self.assertTrue(again.existed)
        self.assertEqual(again.case.id, ok.case.id)
        self.assertEqual(s.demctl("health").returncode, 0)

    def test_the_python_client_submits_scenes_and_scene_sweeps(self):
        s = self.make("scenepy", demd_args=["--local-workers", "2"])
        s.start_demd()
        path = write_scene(os.path.join(s.dir, "mine"), SCENE)
        self.assertEqual(demsvc.client.named_files(json.dumps(SCENE)), ["meshes/tet.stl"])
        with demsvc.Client(s.addr) as c:
            case = c.submit_scene(path)["case"]
            self.assertEqual(case["spec"]["scene"]["name"], "scene.json")
            sweep = c.submit_scene_sweep(path, vary={"stages.run.time": [0.05, 0.1]},
                                         replicates={"insertion[0].seed": [4, 5]})
            self.assertEqual(len(sweep["case_ids"]), 4)
            self.assertEqual(c.watch(case["id"], timeout=120)["state"], "succeeded")
            self.assertEqual(c.watch(sweep["sweep"]["id"], timeout=180)["state"], "succeeded")
            res = c.result(case["id"])
            self.assertEqual(res["result"]["scalars"]["bodies"], 60)
            stats = c.sweep_stats(sweep["sweep"]["id"])
            self.assertEqual([g["values"] for g in stats["groups"]],
                             [{"stages.run.time": "0.05"}, {"stages.run.time": "0.1"}])
            self.assertAlmostEqual(stats["groups"][0]["mean"]["simulated_time_s"], 0.05,
                                   delta=2e-4)
            with self.assertRaises(demsvc.DemError) as e:
                c.submit_scene_sweep(path, vary={"stages.run.time": [float("nan")]})
            self.assertIn("vary[0].values[0]", e.exception.details)
            with self.assertRaises(ValueError):
                c.submit_scene(json.dumps(SCENE))  # names a mesh, no files given


if __name__ == "__main__":
    unittest.main()
