"""Soak test (issue 18): clients submit, watch, cancel and download while workers are killed
with SIGKILL and demd is SIGKILLed and restarted, for a bounded time and count, on loopback.

At the end it waits for every case to end and prints: requests served, their p50/p99 latency,
cases submitted, lost (0), duplicated (0), results missing (0), and demd's RSS and threads
at the start and at the end of its last life. Exit status 1 if anything was lost or
duplicated, or a succeeded case has no result or an unreadable file.

usage: DEMSVC_BUILD=build python3 tests/service/soak.py [--seconds 60] [--max-cases 200]
       [--workers 2] [--kill-worker-every 7] [--kill-demd-every 20]
"""
import argparse
import hashlib
import os
import random
import signal
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(__file__))
from harness import CHEAP_OVERRIDES, Service, stubs, wait_for  # noqa: E402

import grpc  # noqa: E402


def proc_status(pid):
    out = {}
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                k, _, v = line.partition(":")
                if k in ("VmRSS", "Threads"):
                    out[k] = v.strip()
    except OSError:
        pass
    return out


class Soak:
    def __init__(self, args):
        self.args = args
        self.pb = stubs()
        # Short leases so that a killed worker's case is leased again within seconds.
        self.s = Service("soak", demd_args=["--lease-seconds", "3", "--max-attempts", "20"])
        self.lock = threading.Lock()
        self.latency = []          # seconds, of every call that returned
        self.failed_calls = 0      # calls that failed while demd was down or restarting
        self.submitted = {}        # idempotency key -> case id
        self.cancelled = set()
        self.downloads = 0
        self.errors = []           # what a client thread found wrong (or died of)
        self.watch_events = 0
        self.stop = threading.Event()
        self.rng = random.Random(7)

    def call(self, fn, *a, **kw):
        t0 = time.monotonic()
        try:
            r = fn(*a, timeout=10, **kw)
        except grpc.RpcError:
            with self.lock:
                self.failed_calls += 1
            return None
        with self.lock:
            self.latency.append(time.monotonic() - t0)
        return r

    def stub(self):
        return self.pb.js_grpc.JobServiceStub(grpc.insecure_channel(self.s.addr))

    def submitter(self, n):
        jobs = self.stub()
        i = 0
        while not self.stop.is_set():
            with self.lock:
                if len(self.submitted) >= self.args.max_cases:
                    break
            key = "soak-%d-%d" % (n, i)
            spec = self.pb.case.CaseSpec(slope_deg=self.rng.choice([30, 45, 65]),
                                         stone_pct=self.rng.choice([0, 30]), preset="tiny",
                                         replicate=i % 3)
            for k, v in CHEAP_OVERRIDES.items():
                setattr(spec.overrides, k, v)
            # The same key until demd answers, even past the stop (an answer lost in a crash may
            # have stored the case): a retry must not add a case, and every case has its key.
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                r = self.call(jobs.SubmitCase,
                              self.pb.js.SubmitCaseRequest(spec=spec, idempotency_key=key))
                if r is not None:
                    with self.lock:
                        self.submitted[key] = r.case.id
                    break
                time.sleep(0.2)
            i += 1
            time.sleep(0.3)

    def ids(self):
        with self.lock:
            return list(self.submitted.values())

    def watcher(self):
        while not self.stop.is_set():
            ids = self.ids()
            if not ids:
                time.sleep(0.2)
                continue
            cid = self.rng.choice(ids)
            try:
                for _ in self.stub().Watch(self.pb.js.WatchRequest(id=cid), timeout=5):
                    with self.lock:
                        self.watch_events += 1
                    if self.stop.is_set():
                        break
            except grpc.RpcError:
                pass

    def canceller(self):
        jobs = self.stub()
        while not self.stop.wait(3.0):
            ids = self.ids()
            if ids:
                cid = self.rng.choice(ids)
                # Counted before the call: a reply lost in a crash may follow a cancel made.
                with self.lock:
                    self.cancelled.add(cid)
                self.call(jobs.Cancel, self.pb.js.CancelRequest(id=cid))

    def reader(self):
        jobs = self.stub()
        while not self.stop.wait(0.5):
            self.call(jobs.ListCases, self.pb.js.ListCasesRequest(page_size=50))
            ids = self.ids()
            if not ids:
                continue
            cid = self.rng.choice(ids)
            r = self.call(jobs.GetCaseResult, self.pb.js.GetCaseResultRequest(id=cid))
            if r is not None and r.artifacts:
                art = self.rng.choice(list(r.artifacts))
                try:
                    data = b"".join(c.data for c in jobs.DownloadArtifact(
                        self.pb.js.DownloadArtifactRequest(case_id=cid, name=art.name),
                        timeout=30))
                except grpc.RpcError:
                    continue
                digest = hashlib.sha256(data).hexdigest()
                with self.lock:
                    if len(data) != art.size_bytes or digest != art.sha256:
                        self.errors.append("%s %s: %d bytes (sha256 %s) served, %d (%s) recorded"
                                           % (cid, art.name, len(data), digest, art.size_bytes,
                                              art.sha256))
                    self.downloads += 1

    def run(self):
        a = self.args
        s = self.s
        s.start_demd()
        first = proc_status(s.demd.pid)
        for w in range(a.workers):
            s.start_worker("w%d" % w)
        def guarded(f, *fa):
            def run():
                try:
                    f(*fa)
                except Exception as e:  # a client thread that dies fails the soak
                    with self.lock:
                        self.errors.append("%s died: %r" % (f.__name__, e))
            return threading.Thread(target=run)
        threads = [guarded(self.submitter, n) for n in range(2)]
        threads += [guarded(f) for f in (self.watcher, self.canceller, self.reader)]
        for t in threads:
            t.start()
        t0 = time.monotonic()
        next_worker_kill = t0 + a.kill_worker_every
        next_demd_kill = t0 + a.kill_demd_every
        worker_kills = demd_kills = 0
        last_life = first
        before_kill = []  # each life's figures just before its SIGKILL
        while time.monotonic() - t0 < a.seconds:
            now = time.monotonic()
            if now >= next_worker_kill:
                name = "w%d" % self.rng.randrange(a.workers)
                s.workers[name].send_signal(signal.SIGKILL)
                s.workers[name].wait()
                s.start_worker(name)
                worker_kills += 1
                next_worker_kill = now + a.kill_worker_every
            if now >= next_demd_kill:
                before_kill.append(proc_status(s.demd.pid))
                s.demd.send_signal(signal.SIGKILL)
                s.demd.wait()
                s.start_demd()
                last_life = proc_status(s.demd.pid)
                demd_kills += 1
                next_demd_kill = now + a.kill_demd_every
            time.sleep(0.2)
        self.stop.set()
        for t in threads:
            t.join(60)
        end_of_life = proc_status(s.demd.pid)
        # Every case ends: the workers carry on without chaos.
        jobs = self.stub()
        final = {"JOB_STATE_SUCCEEDED", "JOB_STATE_FAILED", "JOB_STATE_CANCELLED"}

        def all_cases():
            out, token = [], ""
            while True:
                r = jobs.ListCases(self.pb.js.ListCasesRequest(page_size=1000, page_token=token),
                                   timeout=30)
                out += list(r.cases)
                token = r.next_page_token
                if not token:
                    return out
        wait_for(lambda: all(self.pb.job.JobState.Name(c.state) in final for c in all_cases()),
                 a.drain_seconds, "every case to end", interval=1.0)
        cases = all_cases()
        by_id = {c.id: c for c in cases}
        submitted = set(self.submitted.values())
        lost = [cid for cid in submitted if cid not in by_id]
        duplicated = len(cases) - len(submitted)
        missing_results = []
        states = {}
        for c in cases:
            name = self.pb.job.JobState.Name(c.state)
            states[name] = states.get(name, 0) + 1
            if name == "JOB_STATE_SUCCEEDED":
                r = jobs.GetCaseResult(self.pb.js.GetCaseResultRequest(id=c.id), timeout=30)
                if not r.HasField("result") or not r.artifacts:
                    missing_results.append(c.id)
            if name == "JOB_STATE_FAILED" and c.id not in self.cancelled:
                missing_results.append(c.id + " failed: " + c.error)
        lat = sorted(self.latency)

        def pct(p):
            return lat[min(len(lat) - 1, int(p * len(lat)))] * 1000 if lat else float("nan")
        print("soak: %.0f s, %d workers (%d SIGKILLs), demd SIGKILLed and restarted %d times" %
              (a.seconds, a.workers, worker_kills, demd_kills))
        print("soak: requests served %d (p50 %.1f ms, p99 %.1f ms); %d refused or cut while demd "
              "was down; %d watch events; %d files downloaded whole" %
              (len(lat), pct(0.5), pct(0.99), self.failed_calls, self.watch_events,
               self.downloads))
        print("soak: cases submitted %d, lost %d, duplicated %d, results missing %d; states %s" %
              (len(submitted), len(lost), duplicated, len(missing_results),
               ", ".join("%s %d" % (k[10:].lower(), v) for k, v in sorted(states.items()))))
        print("soak: demd at its first start RSS %s, threads %s; last life: at start RSS %s, "
              "threads %s, at the end RSS %s, threads %s" %
              (first.get("VmRSS"), first.get("Threads"), last_life.get("VmRSS"),
               last_life.get("Threads"), end_of_life.get("VmRSS"), end_of_life.get("Threads")))
        if before_kill:
            print("soak: each killed life just before its SIGKILL: RSS %s; threads %s" %
                  (", ".join(b.get("VmRSS", "?") for b in before_kill),
                   ", ".join(b.get("Threads", "?") for b in before_kill)))
        # Every case ended cancelled was one a cancel was sent for.
        stray = [c.id for c in cases if self.pb.job.JobState.Name(c.state) ==
                 "JOB_STATE_CANCELLED" and c.id not in self.cancelled]
        ok = not lost and duplicated == 0 and not missing_results and not stray and \
            not self.errors
        if not ok:
            print("soak: FAILED: lost %s, duplicated %d, results missing %s, cancelled unasked "
                  "%s, client errors %s" % (lost, duplicated, missing_results, stray,
                                            self.errors))
            s.dump_logs()
        return ok


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seconds", type=float, default=60)
    p.add_argument("--max-cases", type=int, default=200)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--kill-worker-every", type=float, default=7)
    p.add_argument("--kill-demd-every", type=float, default=20)
    p.add_argument("--drain-seconds", type=float, default=600)
    soak = Soak(p.parse_args())
    try:
        ok = soak.run()
    finally:
        soak.stop.set()
        soak.s.close()
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
