"""The Python client (client/python/demsvc, built into <build>/python) against a real demd:
the guide's example script drives a small sweep end to end; the client's answers agree with
the files the cases wrote; bad input is refused naming the field; tokens and TLS.

Run one: DEMSVC_BUILD=build python3 tests/service/python_client_test.py PythonLibraryTest
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402
from harness import CHEAP_OVERRIDES, BUILD, SRC  # noqa: E402
from service_test import ServiceCase  # noqa: E402

PYDIR = os.path.join(BUILD, "python")
sys.path.insert(0, PYDIR)
import demsvc  # noqa: E402

EXAMPLE = os.path.join(SRC, "examples", "python", "small_sweep.py")


class PythonLibraryTest(ServiceCase):
    def test_the_guides_script_runs_a_small_sweep_end_to_end(self):
        s = self.make("pyex", demd_args=["--local-workers", "2"])
        s.start_demd()
        out = os.path.join(s.dir, "out")
        sets = []
        for k, v in CHEAP_OVERRIDES.items():
            sets += ["--set", "%s=%g" % (k, v)]
        r = subprocess.run([sys.executable, EXAMPLE, "--server", s.addr, "--slopes", "45",
                            "--stones", "0,30", "--preset", "tiny", "--out", out] + sets,
                           capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, PYTHONPATH=PYDIR))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("2 succeeded, 0 failed", r.stdout)
        self.assertIn("running", r.stdout)  # the callback saw the cases run
        files = sorted(os.listdir(out))
        self.assertEqual(len(files), 2, files)
        # What the client read agrees with what the worker wrote (result.json) and with demctl.
        with demsvc.Client(s.addr) as c:
            sweep = c.sweeps()[0]
            self.assertEqual(sweep["state"], "succeeded")
            self.assertEqual(sweep["total"], 2)
            for case in c.cases(sweep_id=sweep["id"]):
                self.assertEqual(case["state"], "succeeded")
                with open(os.path.join(out, case["id"] + ".result.json")) as f:
                    written = json.load(f)
                res = c.result(case["id"])
                self.assertAlmostEqual(res["result"]["scalars"]["runout_m"], written["runout_m"],
                                       delta=1e-9)
                self.assertEqual(res["result"]["runout_m"], res["result"]["scalars"]["runout_m"])
                self.assertEqual(case["spec"]["overrides"], CHEAP_OVERRIDES)
                names = {a["name"]: a for a in res["artifacts"]}
                data = c.download(case["id"], "case_series.csv")
                self.assertEqual(len(data), names["case_series.csv"]["size_bytes"])
                self.assertGreater(len(c.progress_history(case["id"])), 0)
                ctl = s.demctl_json("results", case["id"])
                self.assertAlmostEqual(ctl["result"]["runout_m"], written["runout_m"], delta=1e-9)
            stats = c.sweep_stats(sweep["id"])
            self.assertEqual(stats["cases_used"], 2)
            self.assertEqual(sorted(g["stone_pct"] for g in stats["groups"]), [0, 30])

    def test_one_case_watched_with_a_callback_then_cancel_and_errors(self):
        s = self.make("pylib", demd_args=["--local-workers", "1"])
        s.start_demd()
        with demsvc.Client(s.addr, timeout=20) as c:
            case = c.submit_case(45, 30, preset="tiny", overrides=CHEAP_OVERRIDES,
                                 idempotency_key="k1")
            self.assertTrue(case["id"].startswith("c-"))
            self.assertFalse(case["existed"])
            self.assertIn(case["state"], ("queued", "running"))
            again = c.submit_case(45, 30, preset="tiny", overrides=CHEAP_OVERRIDES,
                                  idempotency_key="k1")
            self.assertTrue(again["existed"])
            self.assertEqual(again["id"], case["id"])
            events = []
            final = c.watch(case["id"], events.append, timeout=200)
            self.assertEqual(final["state"], "succeeded")
            self.assertTrue(events[-1]["done"])
            # Each change of the case came to the callback: from queued or running (the first
            # event is the case as it stands) to succeeded.
            states = [e["case"]["state"] for e in events if e["case"]]
            self.assertIn(states[0], ("queued", "running"), states)
            self.assertEqual(states[-1], "succeeded", states)
            self.assertIsNotNone(events[-1]["case"]["progress"])
            path = os.path.join(s.dir, "result.json")
            self.assertEqual(c.download(case["id"], "result.json", path), path)
            with open(path) as f:
                self.assertEqual(json.load(f)["case"]["slope_deg"], 45)
            self.assertFalse(os.path.exists(path + ".part"))
            # A queued case cancelled (no worker will be free before: the one worker is idle,
            # so cancel right after submitting and accept either end).
            later = c.submit_case(30, 0, preset="tiny", overrides=CHEAP_OVERRIDES)
            self.assertGreaterEqual(c.cancel(later["id"]), 0)
            ended = c.watch(later["id"], timeout=200)
            self.assertIn(ended["state"], ("cancelled", "succeeded"))
            self.assertEqual(len(c.cases(state="succeeded")) + len(c.cases(state="cancelled")), 2)

            # Refusals name the field.
            with self.assertRaises(demsvc.DemError) as e:
                c.submit_case(95, 30)
            self.assertEqual(e.exception.code, "INVALID_ARGUMENT")
            self.assertIn("slope_deg", e.exception.details)
            with self.assertRaises(demsvc.DemError) as e:
                c.submit_case(45, 30, overrides={"density_kg_m3": -1})
            self.assertIn("density_kg_m3", e.exception.details)
            with self.assertRaises(ValueError) as v:
                c.submit_case(45, 30, overrides={"densty_kg_m3": 2000})
            self.assertIn("densty_kg_m3", str(v.exception))
            with self.assertRaises(ValueError) as v:
                c.submit_case(45, 30, overrides={"density_kg_m3": "heavy"})
            self.assertIn("density_kg_m3", str(v.exception))
            with self.assertRaises(ValueError):
                c.cases(state="done")
            with self.assertRaises(demsvc.DemError) as e:
                c.case("c-999999")
            self.assertEqual(e.exception.code, "NOT_FOUND")
            with self.assertRaises(demsvc.DemError) as e:
                c.download(case["id"], "no_such_file.csv")
            self.assertEqual(e.exception.code, "NOT_FOUND")
        # Nobody listening: UNAVAILABLE, not a hang.
        with demsvc.Client("127.0.0.1:%d" % harness.free_port(), timeout=3) as c:
            with self.assertRaises(demsvc.DemError) as e:
                c.sweeps()
            self.assertEqual(e.exception.code, "UNAVAILABLE")

    def test_a_watch_rides_out_a_demd_restart(self):
        # No worker at first: the case waits queued while demd is killed and started again,
        # this time with a worker; the watch that began before carries on to the end.
        s = self.make("pyrestart")
        s.start_demd()
        with demsvc.Client(s.addr, timeout=10) as c:
            case = c.submit_case(45, 30, preset="tiny", overrides=CHEAP_OVERRIDES)
            result, events = {}, []

            def follow():
                try:
                    result["final"] = c.watch(case["id"], events.append, timeout=200)
                except Exception as e:  # noqa: BLE001 (reported below)
                    result["error"] = e

            t = threading.Thread(target=follow)
            t.start()
            harness.wait_for(lambda: events, 10, "the first watch event")
            s.stop_demd(signal.SIGKILL)
            time.sleep(2)
            s.start_demd(extra=["--local-workers", "1"])
            t.join(240)
            self.assertFalse(t.is_alive())
            self.assertNotIn("error", result, result.get("error"))
            self.assertEqual(result["final"]["state"], "succeeded")
            self.assertEqual(events[0]["case"]["state"], "queued")

    def test_tokens_and_tls(self):
        s = self.make("pytls", tokens=[("client", "py-secret")])
        cert, key = os.path.join(s.dir, "cert.pem"), os.path.join(s.dir, "key.pem")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                        "-subj", "/CN=localhost", "-addext",
                        "subjectAltName=DNS:localhost,IP:127.0.0.1", "-keyout", key, "-out",
                        cert], check=True, capture_output=True)
        s.demd_args = ["--tls-cert", cert, "--tls-key", key]
        s.addr = "localhost:%d" % s.port
        os.environ["DEMCTL_TLS_CA"] = cert
        self.addCleanup(os.environ.pop, "DEMCTL_TLS_CA")
        os.environ["DEMCTL_TOKEN"] = "py-secret"
        self.addCleanup(os.environ.pop, "DEMCTL_TOKEN")
        s.start_demd()
        with demsvc.Client(s.addr, token="py-secret", tls=True, ca_file=cert) as c:
            self.assertEqual(c.sweeps(), [])
            case = c.submit_case(45, 30, preset="tiny")
            self.assertEqual(c.case(case["id"])["id"], case["id"])
        with demsvc.Client(s.addr, token="wrong", tls=True, ca_file=cert) as c:
            with self.assertRaises(demsvc.DemError) as e:
                c.sweeps()
            self.assertEqual(e.exception.code, "UNAUTHENTICATED")
        with demsvc.Client(s.addr, token="", tls=True, ca_file=cert) as c:
            with self.assertRaises(demsvc.DemError) as e:
                c.sweeps()
            self.assertEqual(e.exception.code, "UNAUTHENTICATED")
        with demsvc.Client(s.addr, token="py-secret", tls=False, timeout=5) as c:
            with self.assertRaises(demsvc.DemError) as e:
                c.sweeps()
            self.assertEqual(e.exception.code, "UNAVAILABLE")


if __name__ == "__main__":
    unittest.main()
