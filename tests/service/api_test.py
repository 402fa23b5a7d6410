"""The API seen from another language (issue 4): Python stubs generated from proto/ with
protoc and grpc_python_plugin talk to a real demd. Bad requests, tokens, 50 concurrent
clients, and a case submitted and read back.

Run one: DEMSVC_BUILD=build python3 tests/service/api_test.py BadRequestTest
"""
import hashlib
import json
import math
import os
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402
from harness import CHEAP_OVERRIDES, Service, stubs, wait_for  # noqa: E402
from service_test import ServiceCase  # noqa: E402

import grpc  # noqa: E402


def case_spec(pb, slope=45.0, stone=30.0, **kw):
    spec = pb.case.CaseSpec(slope_deg=slope, stone_pct=stone, preset=kw.pop("preset", "tiny"))
    for k, v in kw.pop("overrides", {}).items():
        setattr(spec.overrides, k, v)
    for k, v in kw.items():
        setattr(spec, k, v)
    return spec


class PythonClientTest(ServiceCase):
    def test_python_submits_a_case_and_reads_its_result(self):
        pb = stubs()
        s = self.make("py", demd_args=["--local-workers", "1"])
        s.start_demd()
        jobs = pb.js_grpc.JobServiceStub(s.channel())
        resp = jobs.SubmitCase(pb.js.SubmitCaseRequest(
            spec=case_spec(pb, overrides=CHEAP_OVERRIDES), idempotency_key="py-1"))
        cid = resp.case.id
        self.assertTrue(cid.startswith("c-"))
        self.assertEqual(resp.case.spec.overrides.total_mass_kg, 8)
        wait_for(lambda: jobs.GetCase(pb.js.GetCaseRequest(id=cid)).state ==
                 pb.job.JOB_STATE_SUCCEEDED, 120, "the case to succeed")
        r = jobs.GetCaseResult(pb.js.GetCaseResultRequest(id=cid))
        self.assertGreater(r.result.runout_m, 0.3)
        self.assertLess(r.result.runout_m, 3.0)
        self.assertEqual(r.result.scalars["runout_m"], r.result.runout_m)
        self.assertEqual(r.result.params["total_mass_kg"], 8)
        self.assertGreater(len(r.result.series), 10)
        self.assertGreater(len(r.result.outline), 3)
        names = {a.name: a for a in r.artifacts}
        data = b"".join(c.data for c in jobs.DownloadArtifact(
            pb.js.DownloadArtifactRequest(case_id=cid, name="result.json")))
        self.assertEqual(len(data), names["result.json"].size_bytes)
        self.assertAlmostEqual(json.loads(data)["runout_m"], r.result.runout_m, delta=1e-9)
        # The stored progress history starts with the first report.
        history = jobs.GetProgressHistory(pb.js.GetProgressHistoryRequest(id=cid)).points
        self.assertGreaterEqual(len(history), 1)
        self.assertGreater(history[0].reported_unix_ms, 0)
        # Watch streams until the end and says so.
        events = list(jobs.Watch(pb.js.WatchRequest(id=cid)))
        self.assertTrue(events[-1].done)
        # The same idempotency key with the same spec returns the same case; with another
        # spec it is refused (the client would be told its case is queued while the earlier
        # one runs).
        again = jobs.SubmitCase(pb.js.SubmitCaseRequest(
            spec=case_spec(pb, overrides=CHEAP_OVERRIDES), idempotency_key="py-1"))
        self.assertTrue(again.existed)
        self.assertEqual(again.case.id, cid)
        with self.assertRaises(grpc.RpcError) as e:
            jobs.SubmitCase(pb.js.SubmitCaseRequest(spec=case_spec(pb), idempotency_key="py-1"))
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("idempotency_key", e.exception.details())
        self.assertIn(cid, e.exception.details())
        # A sweep's spec holds a map (labels), whose order on the wire is not fixed: the same
        # sweep again is the same sweep, another one is refused.
        labels = {"k%d" % i: "v%d" % i for i in range(8)}
        sw = pb.js.SubmitSweepRequest(idempotency_key="py-s", spec=pb.case.SweepSpec(
            name="again", labels=labels, slopes_deg=[45], stone_pcts=[30],
            base=case_spec(pb, overrides=CHEAP_OVERRIDES)))
        first = jobs.SubmitSweep(sw)
        second = jobs.SubmitSweep(sw)
        self.assertTrue(second.existed)
        self.assertEqual(second.sweep.id, first.sweep.id)
        sw.spec.stone_pcts[0] = 50
        with self.assertRaises(grpc.RpcError) as e:
            jobs.SubmitSweep(sw)
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("idempotency_key", e.exception.details())
        jobs.Cancel(pb.js.CancelRequest(id=first.sweep.id))
        health = pb.health_grpc.HealthStub(s.channel()).Check(pb.health.HealthCheckRequest())
        self.assertEqual(health.status, pb.health.HealthCheckResponse.SERVING)

    def test_server_reflection_lists_the_services(self):
        # grpc.reflection.v1alpha by hand (python3-grpcio has no reflection client):
        # ServerReflectionRequest{list_services: ""} is field 7, an empty string.
        s = self.make("refl")
        s.start_demd()
        call = s.channel().stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        reply = b"".join(call(iter([b"\x3a\x00"]), timeout=10))
        for service in [b"dem.v1.JobService", b"dem.v1.WorkerService", b"grpc.health.v1.Health"]:
            self.assertIn(service, reply)


class BadRequestTest(ServiceCase):
    def test_every_bad_field_is_named_and_the_server_stays_up(self):
        pb = stubs()
        s = self.make("bad")
        s.start_demd()
        ch = s.channel()
        jobs = pb.js_grpc.JobServiceStub(ch)
        work = pb.ws_grpc.WorkerServiceStub(ch)
        J = pb.js

        def sweep(**kw):
            spec = pb.case.SweepSpec(slopes_deg=kw.pop("slopes", [45]),
                                     stone_pcts=kw.pop("stones", [30]),
                                     base=kw.pop("base", pb.case.CaseSpec(preset="tiny")))
            for k, v in kw.items():
                if k == "labels":
                    spec.labels.update(v)
                else:
                    setattr(spec, k, v)
            return J.SubmitSweepRequest(spec=spec)

        bad = [
            ("spec.slope_deg", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, slope=0)))),
            ("spec.slope_deg", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, slope=90)))),
            ("spec.slope_deg", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, slope=math.nan)))),
            ("spec.stone_pct", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, stone=-1)))),
            ("spec.stone_pct", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, stone=100.5)))),
            ("spec.replicate", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, replicate=-1)))),
            ("spec.seed", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, seed=-5)))),
            ("spec.preset", lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, preset="huge")))),
            ("total_mass_kg", lambda: jobs.SubmitCase(J.SubmitCaseRequest(
                spec=case_spec(pb, overrides={"total_mass_kg": -3})))),
            ("fine_diameter_m", lambda: jobs.SubmitCase(J.SubmitCaseRequest(
                spec=case_spec(pb, overrides={"fine_diameter_m": 0})))),
            ("restitution", lambda: jobs.SubmitCase(J.SubmitCaseRequest(
                spec=case_spec(pb, overrides={"restitution": 1.5})))),
            ("shear_modulus_pa", lambda: jobs.SubmitCase(J.SubmitCaseRequest(
                spec=case_spec(pb, overrides={"shear_modulus_pa": math.inf})))),
            ("idempotency_key", lambda: jobs.SubmitCase(J.SubmitCaseRequest(
                spec=case_spec(pb), idempotency_key="k" * 129))),
            ("spec.slopes_deg", lambda: jobs.SubmitSweep(sweep(slopes=[]))),
            ("spec.slopes_deg[1]", lambda: jobs.SubmitSweep(sweep(slopes=[30, 95]))),
            ("spec.stone_pcts", lambda: jobs.SubmitSweep(sweep(stones=list(range(65))))),
            ("spec.stone_pcts[0]", lambda: jobs.SubmitSweep(sweep(stones=[-10]))),
            ("spec.replicates", lambda: jobs.SubmitSweep(sweep(replicates=101))),
            ("cases", lambda: jobs.SubmitSweep(sweep(slopes=list(range(1, 61)),
                                                     stones=list(range(60)), replicates=3))),
            ("spec.name", lambda: jobs.SubmitSweep(sweep(name="n" * 201))),
            ("spec.labels", lambda: jobs.SubmitSweep(sweep(labels={"k": "v" * 101}))),
            ("spec.base.overrides.poisson_ratio", lambda: jobs.SubmitSweep(
                sweep(base=case_spec(pb, overrides={"poisson_ratio": 0.7})))),
            ("spec.base.preset", lambda: jobs.SubmitSweep(sweep(base=case_spec(pb, preset="x")))),
            ("id", lambda: jobs.GetCase(J.GetCaseRequest(id="x-1"))),
            ("id", lambda: jobs.GetSweep(J.GetSweepRequest(id="s-abc"))),
            ("id", lambda: jobs.Watch(J.WatchRequest(id="c-")).next()),
            ("page_size", lambda: jobs.ListCases(J.ListCasesRequest(page_size=5000))),
            ("page_token", lambda: jobs.ListCases(J.ListCasesRequest(page_token="zz"))),
            ("sweep_id", lambda: jobs.ListCases(J.ListCasesRequest(sweep_id="c-1"))),
            ("case_id", lambda: jobs.DownloadArtifact(J.DownloadArtifactRequest(case_id="1", name="a")).next()),
            ("worker_id", lambda: work.Lease(pb.ws.LeaseRequest(worker_id="", wait_s=0))),
            ("wait_s", lambda: work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=100))),
            ("resumable_case_ids[1]", lambda: work.Lease(pb.ws.LeaseRequest(
                worker_id="w", wait_s=0, resumable_case_ids=["c-1", "s-2"]))),
            ("case_id", lambda: work.Complete(pb.ws.CompleteRequest(case_id="c-x", lease_id="l"))),
            ("case_ids[1]", lambda: work.FinishedCases(pb.ws.FinishedCasesRequest(
                case_ids=["c-1", "c-1/../c-2"]))),
            ("case_ids", lambda: work.FinishedCases(pb.ws.FinishedCasesRequest(
                case_ids=["c-1"] * 1001))),
        ]
        for field, call in bad:
            with self.assertRaises(grpc.RpcError, msg=field) as cm:
                call()
            self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT,
                             "%s: %s" % (field, cm.exception.details()))
            self.assertIn(field, cm.exception.details())
        # Every override, one at a time: negative and non-finite values are refused by name.
        for f in pb.case.FlumeOverrides.DESCRIPTOR.fields:
            for value in [-1.0, math.nan]:
                with self.assertRaises(grpc.RpcError, msg=f.name) as cm:
                    jobs.SubmitCase(J.SubmitCaseRequest(
                        spec=case_spec(pb, overrides={f.name: value})))
                self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT, f.name)
                self.assertIn("spec.overrides." + f.name, cm.exception.details())
        # Unknown ids are NOT_FOUND; a stale lease is FAILED_PRECONDITION.
        for call in [lambda: jobs.GetCase(J.GetCaseRequest(id="c-999")),
                     lambda: jobs.GetSweepStats(J.GetSweepStatsRequest(id="s-42")),
                     lambda: jobs.Cancel(J.CancelRequest(id="c-77"))]:
            with self.assertRaises(grpc.RpcError) as cm:
                call()
            self.assertEqual(cm.exception.code(), grpc.StatusCode.NOT_FOUND)
        ok = jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb)))
        later = jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, slope=65.0)))
        # A worker holding a resume point of the later case gets it before the older one.
        resumed = work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=1,
                                                resumable_case_ids=["c-999", later.case.id]))
        self.assertEqual(resumed.case_id, later.case.id)
        lease = work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=1,
                                              resumable_case_ids=[later.case.id]))
        self.assertEqual(lease.case_id, ok.case.id)  # the preferred one is no longer queued
        # Of a worker's case folders, only those of finished cases are reported (to delete):
        # not running ones, not ids demd does not know.
        dropped = jobs.SubmitCase(J.SubmitCaseRequest(spec=case_spec(pb, slope=30.0)))
        jobs.Cancel(J.CancelRequest(id=dropped.case.id))
        # Ids come back exactly as sent.
        padded = dropped.case.id.replace("-", "-0")
        finished = work.FinishedCases(pb.ws.FinishedCasesRequest(
            case_ids=["c-999", ok.case.id, dropped.case.id, later.case.id, padded]))
        self.assertEqual(list(finished.case_ids), [dropped.case.id, padded])
        with self.assertRaises(grpc.RpcError) as cm:
            work.Complete(pb.ws.CompleteRequest(case_id=ok.case.id, lease_id="not-mine"))
        self.assertEqual(cm.exception.code(), grpc.StatusCode.FAILED_PRECONDITION)
        bad_name = iter([pb.ws.UploadChunk(case_id=ok.case.id, lease_id=lease.lease_id,
                                           name="../../etc/passwd", data=b"x", total_bytes=1,
                                           sha256=hashlib.sha256(b"x").hexdigest())])
        with self.assertRaises(grpc.RpcError) as cm:
            work.UploadArtifact(bad_name)
        self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("name", cm.exception.details())
        # demctl names the flag or the field too, with distinct exit codes.
        r = s.demctl("submit", "--slope", "95", "--stone", "30")
        self.assertEqual(r.returncode, 6)
        self.assertIn("spec.slope_deg", r.stderr)
        r = s.demctl("submit", "--slope", "abc", "--stone", "30")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--slope", r.stderr)
        r = s.demctl("submit", "--slope", "45", "--stone", "30", "--set", "nonsense=1")
        self.assertEqual(r.returncode, 2)
        self.assertEqual(s.demctl("status", "c-999").returncode, 5)
        self.assertEqual(s.demctl("health").returncode, 0)
        self.assertIsNone(s.demd.poll())


class AuthTest(ServiceCase):
    def test_tokens_and_roles(self):
        pb = stubs()
        tokens = [("client", "client-token-1"), ("worker", "worker-token-1"),
                  ("admin", "admin-token-1")]
        s = self.make("auth", tokens=tokens, demd_args=["--local-workers", "1"])
        s.start_demd()
        ch = s.channel()
        jobs = pb.js_grpc.JobServiceStub(ch)
        work = pb.ws_grpc.WorkerServiceStub(ch)
        J = pb.js

        def md(token):
            return [("authorization", "Bearer " + token)] if token else []

        def code(call):
            try:
                call()
                return grpc.StatusCode.OK
            except grpc.RpcError as e:
                return e.code()

        spec = case_spec(pb, overrides=CHEAP_OVERRIDES)
        self.assertEqual(code(lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=spec))),
                         grpc.StatusCode.UNAUTHENTICATED)
        self.assertEqual(code(lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=spec),
                                                      metadata=md("wrong-token-9"))),
                         grpc.StatusCode.UNAUTHENTICATED)
        self.assertEqual(code(lambda: jobs.SubmitCase(J.SubmitCaseRequest(spec=spec),
                                                      metadata=md("worker-token-1"))),
                         grpc.StatusCode.PERMISSION_DENIED)
        self.assertEqual(code(lambda: work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=0),
                                                 metadata=md("client-token-1"))),
                         grpc.StatusCode.PERMISSION_DENIED)
        self.assertEqual(code(lambda: work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=0))),
                         grpc.StatusCode.UNAUTHENTICATED)
        self.assertEqual(code(lambda: jobs.ListCases(J.ListCasesRequest(),
                                                     metadata=md("admin-token-1"))),
                         grpc.StatusCode.OK)
        # demctl: missing or wrong token -> exit 4 with the reason; the client token works,
        # and the local worker (with the token demd made for it) runs the case.
        r = s.demctl("list")
        self.assertEqual(r.returncode, 4)
        self.assertIn("missing token", r.stderr)
        self.assertEqual(s.demctl("list", token="nope-nope-nope").returncode, 4)
        cid = s.demctl_json("submit", "--slope", "45", "--stone", "30", *harness.CHEAP,
                            token="client-token-1")["id"]
        w = s.demctl("watch", cid, token="client-token-1", timeout=120)
        self.assertEqual(w.returncode, 0, w.stderr)
        # An external worker with a client token is refused and says why.
        bad = s.start_worker("impostor", token="client-token-1")
        self.assertEqual(bad.wait(30), 2)
        self.assertIn("refused", s.log("worker-impostor"))


class TlsTest(ServiceCase):
    def test_tls_when_a_certificate_is_given(self):
        s = self.make("tls")
        cert, key = os.path.join(s.dir, "cert.pem"), os.path.join(s.dir, "key.pem")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                        "-subj", "/CN=localhost", "-addext",
                        "subjectAltName=DNS:localhost,IP:127.0.0.1", "-keyout", key, "-out",
                        cert], check=True, capture_output=True)
        s.demd_args = ["--tls-cert", cert, "--tls-key", key, "--local-workers", "1"]
        s.addr = "localhost:%d" % s.port
        os.environ["DEMCTL_TLS_CA"] = cert
        self.addCleanup(os.environ.pop, "DEMCTL_TLS_CA")
        s.start_demd()  # waits on demctl health over TLS
        cid = s.demctl_json("submit", "--slope", "45", "--stone", "30", *harness.CHEAP)["id"]
        # The local worker connects with TLS too (demd passes it the certificate).
        self.assertEqual(s.demctl("watch", cid, timeout=120).returncode, 0)
        # A plaintext client gets nowhere.
        env = dict(os.environ, DEMCTL_SERVER=s.addr)
        env.pop("DEMCTL_TLS_CA")
        r = subprocess.run([harness.DEMCTL, "health"], env=env, capture_output=True, text=True)
        self.assertEqual(r.returncode, 3, r.stderr)


class ConcurrencyTest(ServiceCase):
    def test_50_clients_submitting_20_cases_each_are_stored_exactly_once(self):
        pb = stubs()
        s = self.make("conc")
        s.start_demd()
        J = pb.js
        errors = []

        def client(k):
            try:
                jobs = pb.js_grpc.JobServiceStub(s.channel())
                for i in range(20):
                    spec = case_spec(pb, slope=10 + k, stone=i, replicate=k * 100 + i)
                    req = J.SubmitCaseRequest(spec=spec, idempotency_key="k%d-%d" % (k, i))
                    first = jobs.SubmitCase(req)
                    if i % 5 == 0:  # a retry with the same key changes nothing
                        again = jobs.SubmitCase(req)
                        assert again.existed and again.case.id == first.case.id
            except Exception as e:  # noqa: BLE001
                errors.append(repr(e))

        t0 = time.time()
        threads = [threading.Thread(target=client, args=(k,)) for k in range(50)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        elapsed = time.time() - t0
        self.assertEqual(errors, [])
        jobs = pb.js_grpc.JobServiceStub(s.channel())
        seen = []
        token = ""
        while True:
            page = jobs.ListCases(J.ListCasesRequest(page_size=300, page_token=token))
            seen += [c.spec.replicate for c in page.cases]
            token = page.next_page_token
            if not token:
                break
        self.assertEqual(len(seen), 1000)
        self.assertEqual(len(set(seen)), 1000)
        print("1,000 submissions from 50 clients in %.1f s" % elapsed)


if __name__ == "__main__":
    unittest.main(verbosity=2)
