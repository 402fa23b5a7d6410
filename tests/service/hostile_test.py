"""Defects found by trying the service as a hostile user would (issue 18), each a test that
failed before its fix: a case that aborted the worker, a corrupt upload message taken as the
upload's end, a long failure reason that broke every listing, a tokens file that opened demd,
and a demd that could not be restarted right after a SIGKILL.

Run one: DEMSVC_BUILD=build python3 tests/service/hostile_test.py HostileTest
"""
import hashlib
import json
import os
import subprocess
import signal
import sqlite3
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from harness import CHEAP_OVERRIDES, DEMCTL, DEMD, WORKER, free_port, stubs, wait_for  # noqa: E402
from service_test import ServiceCase  # noqa: E402

import grpc  # noqa: E402


class HostileTest(ServiceCase):
    def demd_with_a_tiny_case(self, name):
        """demd (no workers) with one tiny 45/30 case queued: the stubs' modules, the set-up,
        its channel, the job and worker stubs and the submission."""
        pb = stubs()
        s = self.make(name)
        s.start_demd()
        ch = s.channel()
        jobs = pb.js_grpc.JobServiceStub(ch)
        work = pb.ws_grpc.WorkerServiceStub(ch)
        sub = jobs.SubmitCase(pb.js.SubmitCaseRequest(
            spec=pb.case.CaseSpec(slope_deg=45, stone_pct=30, preset="tiny")))
        return pb, s, ch, jobs, work, sub

    def test_a_case_past_every_count_fails_with_its_cause_and_the_worker_lives(self):
        # 18.1: density 1e-300 passes the range check, but makes 30 kg ~1e305 particles; the
        # count overflowed lround and the worker died by SIGABRT on each lease. 18.7: demd now
        # refuses it at submission with the worker's own estimate ...
        pb = stubs()
        s = self.make("abort")
        s.start_demd()
        r = s.demctl("submit", "--slope", "45", "--stone", "0", "--preset", "tiny", "--set",
                     "density_kg_m3=1e-300", "--json")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("spec.overrides", r.stderr)
        self.assertIn("density_kg_m3", r.stderr)
        self.assertIn("particles; at most", r.stderr)
        # ... and a worker handed such a case (stored by an older demd: the row edited here)
        # fails it with the cause, on the first attempt, and lives.
        r = s.demctl("submit", "--slope", "45", "--stone", "0", "--preset", "tiny", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        cid = json.loads(r.stdout)["id"]
        s.stop_demd()
        spec = pb.case.CaseSpec(slope_deg=45, stone_pct=0, preset="tiny")
        spec.overrides.density_kg_m3 = 1e-300
        db = sqlite3.connect(os.path.join(s.data, "demd.sqlite"))
        with db:
            db.execute("UPDATE cases SET spec = ? WHERE id = ?",
                       (spec.SerializeToString(), int(cid.split("-")[1])))
        db.close()
        s.start_demd()
        worker = s.start_worker("w")
        c = wait_for(lambda: (lambda c: c if c["state"] in ("JOB_STATE_FAILED", "JOB_STATE_SUCCEEDED") else None)(
            self.case(s, cid)), 60, "the case to end")
        self.assertEqual(c["state"], "JOB_STATE_FAILED")
        self.assertIn("density_kg_m3", c["error"])
        self.assertIn("particles; at most", c["error"])
        self.assertEqual(c.get("attempts", 0), 1)  # refused as the case's fault, not retried
        self.assertIsNone(worker.poll(), "the worker died")

    def test_an_upload_that_did_not_arrive_whole_is_refused(self):
        # 18.3: a message that does not parse ends the server's reading like the end of the
        # stream; it was taken as the end, the file stored truncated and OK returned.
        pb, s, ch, jobs, work, sub = self.demd_with_a_tiny_case("upload")
        lease = work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=1))
        self.assertEqual(lease.case_id, sub.case.id)
        data = b"0123456789" * 1000
        digest = hashlib.sha256(data).hexdigest()

        def first(**kw):
            return pb.ws.UploadChunk(case_id=lease.case_id, lease_id=lease.lease_id,
                                     name="series.csv", data=data[:4000], **kw)

        raw = ch.stream_unary("/dem.v1.WorkerService/UploadArtifact",
                              request_serializer=None,
                              response_deserializer=pb.ws.UploadReply.FromString)
        # Field 4 (data) announcing 2^31 bytes that never come: the message cannot parse.
        corrupt = b"\x22\x80\x80\x80\x80\x08" + b"x" * 10
        rest = pb.ws.UploadChunk(data=data[4000:]).SerializeToString()
        with self.assertRaises(grpc.RpcError) as cm:
            raw(iter([first(total_bytes=len(data), sha256=digest).SerializeToString(), corrupt,
                      rest]))
        self.assertEqual(cm.exception.code(), grpc.StatusCode.DATA_LOSS, cm.exception.details())
        self.assertIn("ended after 4000 of its 10000 bytes", cm.exception.details())
        # Whole but not the bytes announced.
        with self.assertRaises(grpc.RpcError) as cm:
            work.UploadArtifact(iter([first(total_bytes=len(data), sha256="0" * 64),
                                      pb.ws.UploadChunk(data=data[4000:])]))
        self.assertEqual(cm.exception.code(), grpc.StatusCode.DATA_LOSS)
        self.assertIn("not the " + "0" * 64 + " announced", cm.exception.details())
        # Without the size or the digest a cut stream could not be told from the end: refused,
        # naming the field.
        for kw, field in (({"sha256": digest}, "total_bytes"),
                          ({"total_bytes": len(data)}, "sha256"),
                          ({"total_bytes": len(data), "sha256": digest.upper()}, "sha256")):
            with self.assertRaises(grpc.RpcError) as cm:
                work.UploadArtifact(iter([first(**kw), pb.ws.UploadChunk(data=data[4000:])]))
            self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
            self.assertIn(field + ":", cm.exception.details())
        # Nothing of these was recorded, so nothing is served.
        with self.assertRaises(grpc.RpcError) as cm:
            list(jobs.DownloadArtifact(pb.js.DownloadArtifactRequest(case_id=lease.case_id,
                                                                     name="series.csv")))
        self.assertEqual(cm.exception.code(), grpc.StatusCode.NOT_FOUND)
        # The same upload whole is stored, and served byte for byte.
        reply = work.UploadArtifact(iter([first(total_bytes=len(data), sha256=digest),
                                          pb.ws.UploadChunk(data=data[4000:])]))
        self.assertEqual((reply.size_bytes, reply.sha256), (len(data), digest))
        got = b"".join(c.data for c in jobs.DownloadArtifact(
            pb.js.DownloadArtifactRequest(case_id=lease.case_id, name="series.csv")))
        self.assertEqual(got, data)
        # A file left in the case folder that no upload recorded is not served.
        folder = os.path.join(s.data, "artifacts", lease.case_id)
        with open(os.path.join(folder, "series.csv.part99-0"), "wb") as f:
            f.write(b"half")
        with self.assertRaises(grpc.RpcError) as cm:
            list(jobs.DownloadArtifact(pb.js.DownloadArtifactRequest(
                case_id=lease.case_id, name="series.csv.part99-0")))
        self.assertEqual(cm.exception.code(), grpc.StatusCode.NOT_FOUND)

    def test_a_progress_stream_cut_by_a_corrupt_message_is_not_ok(self):
        # 18.3, the progress half: a message that does not parse ended the stream with OK, like
        # the worker's own end. The worker now closes with a report marked `last`.
        pb, s, ch, jobs, work, sub = self.demd_with_a_tiny_case("progress")
        lease = work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=1))
        self.assertEqual(lease.case_id, sub.case.id)

        def report(**kw):
            return pb.ws.ProgressReport(case_id=lease.case_id, lease_id=lease.lease_id,
                                        progress=pb.job.Progress(phase="settling", step=10), **kw)

        raw = ch.stream_stream("/dem.v1.WorkerService/StreamProgress", request_serializer=None,
                               response_deserializer=pb.ws.ProgressReply.FromString)
        corrupt = b"\x1a\x80\x80\x80\x80\x08" + b"x" * 10  # field 3 announcing 2^31 bytes
        with self.assertRaises(grpc.RpcError) as cm:
            list(raw(iter([report().SerializeToString(), corrupt,
                           report(last=True).SerializeToString()])))
        self.assertEqual(cm.exception.code(), grpc.StatusCode.DATA_LOSS, cm.exception.details())
        self.assertIn("closing report", cm.exception.details())
        # A whole stream, closed by the worker: OK, and its progress stored.
        replies = list(work.StreamProgress(iter([report(), report(last=True)])))
        self.assertEqual(len(replies), 2)
        self.assertFalse(replies[-1].lease_lost)
        self.assertEqual(jobs.GetCase(pb.js.GetCaseRequest(id=lease.case_id)).progress.step, 10)
        # A phase of a megabyte (found by review: stored and served in every listing) is cut.
        big = pb.ws.ProgressReport(case_id=lease.case_id, lease_id=lease.lease_id, last=True,
                                   progress=pb.job.Progress(phase="\u00e9" * 500000, step=11))
        list(work.StreamProgress(iter([big])))
        got = jobs.GetCase(pb.js.GetCaseRequest(id=lease.case_id)).progress
        self.assertEqual(got.step, 11)
        self.assertLessEqual(len(got.phase.encode()), 64)
        self.assertGreater(len(jobs.ListCases(pb.js.ListCasesRequest()).cases), 0)

    def test_a_worker_does_not_touch_paths_a_forged_case_id_names(self):
        # Found by review: the worker named its case folder after the lease's case id and
        # emptied it, so a forged or broken demd answering "../victim" had it delete a folder
        # beside its work folder. A fake demd here leases exactly that.
        pb = stubs()
        from concurrent import futures
        d = self.make("forged")
        victim = os.path.join(d.dir, "victim")
        os.makedirs(victim)
        with open(os.path.join(victim, "keep.txt"), "w") as f:
            f.write("mine")
        leased = []

        class FakeDemd(pb.ws_grpc.WorkerServiceServicer):
            def Lease(self, request, context):
                if leased:
                    context.abort(grpc.StatusCode.NOT_FOUND, "no queued case")
                leased.append(request.worker_id)
                return pb.ws.LeaseResponse(case_id="../victim", lease_id="l",
                                           spec=pb.case.CaseSpec(slope_deg=45, stone_pct=30,
                                                                 preset="tiny"))

        server = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
        pb.ws_grpc.add_WorkerServiceServicer_to_server(FakeDemd(), server)
        port = server.add_insecure_port("127.0.0.1:0")
        server.start()
        work = os.path.join(d.dir, "work")
        os.makedirs(work)
        worker = subprocess.Popen([WORKER, "serve", "--server", "127.0.0.1:%d" % port, "--work",
                                   work], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  text=True)
        try:
            wait_for(lambda: leased, 30, "the worker to lease")
            time.sleep(2)
            self.assertIsNone(worker.poll(), "the worker died")
        finally:
            worker.terminate()
            out = worker.communicate(timeout=30)[0]
            server.stop(0)
        self.assertTrue(os.path.exists(os.path.join(victim, "keep.txt")), out)
        self.assertIn("not of the form c-N", out)

    def test_a_worker_checks_what_demd_says_it_stored(self):
        # 18.3, the worker's half: it compared nothing in demd's upload reply. A fake demd here
        # answers every upload with another size and digest than were sent: the worker tries a
        # few times, never completes the case, and fails it (for a retry) saying why.
        pb = stubs()
        from concurrent import futures
        d = self.make("reply")
        calls = {"lease": 0, "uploads": [], "complete": 0, "fail": []}

        class FakeDemd(pb.ws_grpc.WorkerServiceServicer):
            def Lease(self, request, context):
                if calls["lease"]:
                    time.sleep(min(request.wait_s, 1))
                    context.abort(grpc.StatusCode.NOT_FOUND, "no queued case")
                calls["lease"] += 1
                spec = pb.case.CaseSpec(slope_deg=45, stone_pct=30, preset="tiny")
                for k, v in CHEAP_OVERRIDES.items():
                    setattr(spec.overrides, k, v)
                return pb.ws.LeaseResponse(case_id="c-1", lease_id="l", spec=spec,
                                           deadline_unix_ms=int(time.time() * 1000) + 60000,
                                           attempt=1)

            def StreamProgress(self, request_iterator, context):
                for report in request_iterator:
                    yield pb.ws.ProgressReply(
                        deadline_unix_ms=int(time.time() * 1000) + 60000)
                    if report.last:
                        return

            def UploadArtifact(self, request_iterator, context):
                chunks = list(request_iterator)
                calls["uploads"].append((chunks[0].name, chunks[0].total_bytes,
                                         chunks[0].sha256))
                return pb.ws.UploadReply(size_bytes=1, sha256="0" * 64)

            def Complete(self, request, context):
                calls["complete"] += 1
                return pb.ws.CompleteReply()

            def Fail(self, request, context):
                calls["fail"].append(request)
                return pb.ws.FailReply()

            def FinishedCases(self, request, context):
                return pb.ws.FinishedCasesReply()

        server = grpc.server(futures.ThreadPoolExecutor(max_workers=8))
        pb.ws_grpc.add_WorkerServiceServicer_to_server(FakeDemd(), server)
        port = server.add_insecure_port("127.0.0.1:0")
        server.start()
        work = os.path.join(d.dir, "work")
        os.makedirs(work)
        worker = subprocess.Popen([WORKER, "serve", "--server", "127.0.0.1:%d" % port, "--work",
                                   work, "--threads", "1"], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True)
        try:
            wait_for(lambda: calls["fail"], 240, "the worker to fail the case")
            self.assertIsNone(worker.poll(), "the worker died")
        finally:
            worker.terminate()
            out = worker.communicate(timeout=30)[0]
            server.stop(0)
        self.assertEqual(calls["complete"], 0, out)
        first = calls["uploads"][0]
        self.assertEqual([u for u in calls["uploads"] if u[0] == first[0]], [first] * 3, out)
        self.assertEqual(len(calls["uploads"]), 3, out)  # it stops at the first file lost
        self.assertEqual(len(first[2]), 64)
        fail = calls["fail"][0]
        self.assertFalse(fail.permanent)
        self.assertFalse(fail.handback)
        self.assertIn("demd stored 1 bytes, SHA-256 " + "0" * 64, fail.reason)
        self.assertIn("sent %d, %s" % (first[1], first[2]), fail.reason)
        self.assertIn("3 uploads lost; giving up", fail.reason)

    def test_a_case_handed_back_after_progress_never_runs_out_of_attempts(self):
        # Session 25: a hand-back was free the first 10 times only, so a long case stopped
        # every night failed at its 13th stop. Now one after the case got further (the step
        # demd last had from its worker passes the last hand-back's) is always free; only
        # hand-backs that get no further use up the 10 and then the attempts.
        pb, s, ch, jobs, work, sub = self.demd_with_a_tiny_case("handbacks")

        def hand_back(step):
            lease = work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=1))
            self.assertEqual(lease.case_id, sub.case.id)
            report = pb.ws.ProgressReport(case_id=lease.case_id, lease_id=lease.lease_id,
                                          last=True,
                                          progress=pb.job.Progress(phase="running", step=step))
            list(work.StreamProgress(iter([report])))
            work.Fail(pb.ws.FailRequest(case_id=lease.case_id, lease_id=lease.lease_id,
                                        reason="worker stopping; handed back", handback=True))
            return jobs.GetCase(pb.js.GetCaseRequest(id=sub.case.id))

        for night in range(15):
            got = hand_back(1000 * (night + 1))
            self.assertEqual(got.state, pb.job.JOB_STATE_QUEUED, night)
            self.assertEqual(got.attempts, 0, night)
        for stuck in range(10):
            self.assertEqual(hand_back(15000).attempts, 0, stuck)
        self.assertEqual(hand_back(15000).attempts, 1)
        self.assertEqual(hand_back(15000).attempts, 2)
        got = hand_back(15000)
        self.assertEqual(got.state, pb.job.JOB_STATE_FAILED)
        self.assertIn("no retry left", got.error)

    def test_a_long_reason_cut_inside_a_character_leaves_listings_working(self):
        # 18.4: the reason was cut at byte 2,000 inside a character; from then on GetCase of
        # that case, ListCases and demctl list failed for everyone.
        pb, s, ch, jobs, work, sub = self.demd_with_a_tiny_case("utf8")
        lease = work.Lease(pb.ws.LeaseRequest(worker_id="w", wait_s=1))
        reason = "x" * 1999 + "\u00e9" * 10
        work.Fail(pb.ws.FailRequest(case_id=lease.case_id, lease_id=lease.lease_id,
                                    reason=reason, permanent=True))
        got = jobs.GetCase(pb.js.GetCaseRequest(id=sub.case.id))
        self.assertEqual(got.error, "x" * 1999)
        self.assertEqual(len(jobs.ListCases(pb.js.ListCasesRequest()).cases), 1)
        r = s.demctl("list")
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_unknown_fields_are_not_stored_and_bad_values_not_echoed_whole(self):
        # 18.5: fields demd does not know were stored with every case (a 1 MiB sweep of 100
        # cases grew the database by 213 MB, and then no listing fitted a reply).
        # 18.8: errors echoed the whole bad value; past about 8 KB the client got
        # RESOURCE_EXHAUSTED instead of the INVALID_ARGUMENT naming the field.
        pb = stubs()
        s = self.make("unknown")
        s.start_demd()
        jobs = pb.js_grpc.JobServiceStub(s.channel())

        def varint(v):
            out = b""
            while True:
                b, v = v & 0x7F, v >> 7
                out += bytes([b | (0x80 if v else 0)])
                if not v:
                    return out

        junk = varint((900 << 3) | 2) + varint(1 << 20) + b"j" * (1 << 20)  # field 900, 1 MiB
        spec = pb.case.CaseSpec(slope_deg=45, stone_pct=30, preset="tiny")
        spec.MergeFromString(junk)
        self.assertGreater(spec.ByteSize(), 1 << 20)
        ids = [jobs.SubmitCase(pb.js.SubmitCaseRequest(spec=spec)).case.id for _ in range(3)]
        sweep = pb.case.SweepSpec(slopes_deg=[30, 45], stone_pcts=[0], base=spec)
        sweep.MergeFromString(junk)
        jobs.SubmitSweep(pb.js.SubmitSweepRequest(spec=sweep))
        for cid in ids:
            self.assertLess(jobs.GetCase(pb.js.GetCaseRequest(id=cid)).spec.ByteSize(), 100)
        listed = jobs.ListCases(pb.js.ListCasesRequest())
        self.assertEqual(len(listed.cases), 5)
        self.assertLess(listed.ByteSize(), 10000)
        self.assertLess(jobs.ListSweeps(pb.js.ListSweepsRequest()).ByteSize(), 1000)
        db = sum(os.path.getsize(os.path.join(s.data, f)) for f in os.listdir(s.data)
                 if f.startswith("demd.sqlite"))
        self.assertLess(db, 1 << 20, "the junk was stored")
        # A megabyte where a short string belongs: the field named, the value cut.
        for call, want in [
                (lambda: jobs.SubmitCase(pb.js.SubmitCaseRequest(spec=pb.case.CaseSpec(
                    slope_deg=45, stone_pct=30, preset="q" * (1 << 20)))), "spec.preset"),
                (lambda: jobs.GetCase(pb.js.GetCaseRequest(id="c-" + "9" * (1 << 20))), "id"),
                (lambda: jobs.ListCases(pb.js.ListCasesRequest(page_token="t" * (1 << 20))),
                 "page_token")]:
            with self.assertRaises(grpc.RpcError) as cm:
                call()
            self.assertEqual(cm.exception.code(), grpc.StatusCode.INVALID_ARGUMENT,
                             cm.exception.details()[:200])
            self.assertIn(want, cm.exception.details())
            self.assertIn("(1048578 bytes)" if want == "id" else "(1048576 bytes)",
                          cm.exception.details())
            self.assertLess(len(cm.exception.details()), 300)

    def test_a_second_demd_is_refused_even_when_demd_lock_was_deleted(self):
        # 18.10: deleting demd.lock let a second demd lock a new file of that name and serve
        # the same data; the folder itself is locked now.
        s = self.make("lockdel")
        s.start_demd()
        os.remove(os.path.join(s.data, "demd.lock"))
        r = subprocess.run([DEMD, "--listen", "127.0.0.1:%d" % free_port(), "--data", s.data],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("is in use by another demd", r.stderr)

    def test_connection_flags_may_come_before_the_command(self):
        # A newcomer's `demctl --server H:P list` was "unknown command '--server'".
        s = self.make("leading")
        s.start_demd()
        env = dict(os.environ)
        env.pop("DEMCTL_SERVER", None)
        for lead in (["--server", s.addr], ["--server=" + s.addr]):
            r = subprocess.run([DEMCTL] + lead + ["submit", "--slope", "45", "--stone", "30",
                                                  "--preset", "tiny", "--json"],
                               capture_output=True, text=True, env=env, timeout=60)
            self.assertEqual(r.returncode, 0, r.stderr)
        r = subprocess.run([DEMCTL, "--server", s.addr, "list"], capture_output=True, text=True,
                           env=env, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(r.stdout.strip().splitlines()), 2, r.stdout)
        r = subprocess.run([DEMCTL, "--server", s.addr], capture_output=True, text=True,
                           env=env, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("missing COMMAND", r.stderr)
        # A flag without its value names the flag, not "missing COMMAND" (`--server list`
        # took "list" for the address).
        for args, said in ((["--server"], "--server needs HOST:PORT"),
                           (["--server", "list"], "('list' is a command)"),
                           (["--token", "status", "c-1"], "--token needs a token")):
            r = subprocess.run([DEMCTL] + args, capture_output=True, text=True, env=env,
                               timeout=60)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn(said, r.stderr)

    def test_a_tokens_file_naming_no_token_stops_demd(self):
        # 18.6: an empty or comments-only --tokens file started demd with every call allowed.
        s = self.make("tokens")
        path = os.path.join(s.dir, "tokens")
        for text in ["", "# client:abcdefgh\n\n"]:
            with open(path, "w") as f:
                f.write(text)
            r = subprocess.run([DEMD, "--listen", s.addr, "--data", s.data, "--tokens", path],
                               capture_output=True, text=True, timeout=30)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("holds no tokens", r.stderr)

    def test_demd_restarts_at_once_after_a_sigkill_with_local_workers(self):
        # 18.11: the lock's descriptor was inherited by the local workers, which outlive a
        # killed demd while they hand back; for 10-20 s a new demd said the data was in use.
        s = self.make("relock", demd_args=["--local-workers", "1", "--worker-binary", WORKER])
        s.start_demd()
        # The tiny preset whole (tens of seconds), so that the case is still running.
        r = s.demctl("submit", "--slope", "45", "--stone", "30", "--preset", "tiny", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        cid = json.loads(r.stdout)["id"]
        wait_for(lambda: self.case(s, cid)["state"] == "JOB_STATE_RUNNING", 60, "the case to run",
                 interval=0.05)
        s.demd.send_signal(signal.SIGKILL)
        s.demd.wait(10)
        t0 = time.time()
        s.start_demd()  # asserts that it serves
        self.assertLess(time.time() - t0, 10)
        self.assertNotIn("is in use by another demd", s.log("demd-2"))


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:], verbosity=2)
