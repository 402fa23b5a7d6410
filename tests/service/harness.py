"""Real processes on loopback for the service tests: demd, dem-worker serve, demctl, and
Python stubs generated from proto/ (the API seen from another language).

The build directory comes from $DEMSVC_BUILD (default ./build), the sources from this file's
location. Each Service lives in its own temporary folder, removed at the end unless
$DEMSVC_KEEP is set (then its path is printed, with the logs).
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.path.abspath(os.environ.get("DEMSVC_BUILD", os.path.join(SRC, "build")))
DEMD = os.path.join(BUILD, "server", "demd")
WORKER = os.path.join(BUILD, "worker", "dem-worker")
DEMCTL = os.path.join(BUILD, "client", "demctl")

# A tiny case made cheaper still (about 4 s on one thread): 8 kg, 1 s of settling at most,
# 1.5 s after the gate. Same flume, same code paths.
CHEAP = ["--preset", "tiny", "--set", "total_mass_kg=8", "--set", "settle_max_time_s=1",
         "--set", "max_run_time_s=1.5"]
CHEAP_OVERRIDES = {"total_mass_kg": 8, "settle_max_time_s": 1, "max_run_time_s": 1.5}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate, timeout, what, interval=0.2):
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))


_stubs = None


def stubs():
    """Generates and imports the Python messages and stubs of proto/ (once per process)."""
    global _stubs
    if _stubs is not None:
        return _stubs
    out = tempfile.mkdtemp(prefix="dem-pystubs-")
    protos = ["dem/v1/case.proto", "dem/v1/job.proto", "dem/v1/job_service.proto",
              "dem/v1/worker_service.proto", "grpc/health/v1/health.proto"]
    subprocess.run(["protoc", "-I", os.path.join(SRC, "proto"), "--python_out=" + out,
                    "--grpc_python_out=" + out,
                    "--plugin=protoc-gen-grpc_python=" + shutil.which("grpc_python_plugin")]
                   + protos, check=True)
    for d in ["dem", "dem/v1", "grpc", "grpc/health", "grpc/health/v1"]:
        open(os.path.join(out, d, "__init__.py"), "a").close()
    # Our generated "grpc" package must not shadow the grpc library itself.
    os.rename(os.path.join(out, "grpc"), os.path.join(out, "grpc_health_gen"))
    for f in ["health_pb2.py", "health_pb2_grpc.py"]:
        p = os.path.join(out, "grpc_health_gen", "health", "v1", f)
        with open(p) as f:
            text = f.read().replace("from grpc.health.v1 import",
                                    "from grpc_health_gen.health.v1 import")
        with open(p, "w") as f:
            f.write(text)
    sys.path.insert(0, out)
    import grpc  # noqa: F401  (the library)
    from dem.v1 import case_pb2, job_pb2, job_service_pb2, job_service_pb2_grpc
    from dem.v1 import worker_service_pb2, worker_service_pb2_grpc
    from grpc_health_gen.health.v1 import health_pb2, health_pb2_grpc

    class S:
        pass
    s = S()
    s.case, s.job, s.js, s.js_grpc = case_pb2, job_pb2, job_service_pb2, job_service_pb2_grpc
    s.ws, s.ws_grpc = worker_service_pb2, worker_service_pb2_grpc
    s.health, s.health_grpc = health_pb2, health_pb2_grpc
    _stubs = s
    return s


class Service:
    """One demd (restartable on the same port and data) and any number of workers."""

    def __init__(self, name, demd_args=(), tokens=None):
        self.dir = tempfile.mkdtemp(prefix="dem-%s-" % name)
        self.data = os.path.join(self.dir, "data")
        self.port = free_port()
        self.addr = "127.0.0.1:%d" % self.port
        self.demd_args = list(demd_args)
        self.tokens_file = None
        if tokens:
            self.tokens_file = os.path.join(self.dir, "tokens")
            with open(self.tokens_file, "w") as f:
                f.write("# role:token\n" + "".join("%s:%s\n" % rt for rt in tokens))
        self.demd = None
        self.workers = {}
        self.starts = 0
        self.logs = []

    # --- processes ---
    def start_demd(self, extra=()):
        self.starts += 1
        log = open(os.path.join(self.dir, "demd-%d.log" % self.starts), "w")
        self.logs.append(log)
        args = [DEMD, "--listen", self.addr, "--data", self.data] + self.demd_args + list(extra)
        if self.tokens_file:
            args += ["--tokens", self.tokens_file]
        self.demd = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
        wait_for(lambda: self.demctl("health").returncode == 0 or self.demd.poll() is not None,
                 15, "demd to serve")
        assert self.demd.poll() is None, "demd exited: " + self.log("demd-%d" % self.starts)
        return self.demd

    def stop_demd(self, sig=signal.SIGTERM, timeout=30):
        self.demd.send_signal(sig)
        rc = self.demd.wait(timeout)
        return rc

    def start_worker(self, name, token=None, args=()):
        log = open(os.path.join(self.dir, "worker-%s.log" % name), "w")
        self.logs.append(log)
        env = dict(os.environ)
        if token:
            env["DEM_WORKER_TOKEN"] = token
        p = subprocess.Popen([WORKER, "serve", "--server", self.addr, "--threads", "1", "--id",
                              name, "--work", os.path.join(self.dir, "work-" + name)] + list(args),
                             stdout=log, stderr=subprocess.STDOUT, env=env)
        self.workers[name] = p
        return p

    def log(self, name):
        with open(os.path.join(self.dir, name + ".log")) as f:
            return f.read()

    def demctl(self, *args, token=None, timeout=600):
        env = dict(os.environ, DEMCTL_SERVER=self.addr)
        env.pop("DEMCTL_TOKEN", None)
        if token:
            env["DEMCTL_TOKEN"] = token
        return subprocess.run([DEMCTL] + list(args), capture_output=True, text=True, env=env,
                              timeout=timeout)

    def demctl_json(self, *args, token=None):
        r = self.demctl(*(list(args) + ["--json"]), token=token)
        assert r.returncode == 0, "demctl %s failed (%d): %s" % (args, r.returncode, r.stderr)
        return json.loads(r.stdout)

    def channel(self):
        import grpc
        return grpc.insecure_channel(self.addr)

    def close(self):
        for p in list(self.workers.values()) + ([self.demd] if self.demd else []):
            if p.poll() is None:
                p.kill()
                p.wait()
        for log in self.logs:
            log.close()
        if os.environ.get("DEMSVC_KEEP"):
            print("kept", self.dir)
        else:
            shutil.rmtree(self.dir, ignore_errors=True)

    def dump_logs(self):
        for f in sorted(os.listdir(self.dir)):
            if f.endswith(".log"):
                print("===== %s =====" % f)
                with open(os.path.join(self.dir, f)) as log:
                    print(log.read()[-6000:])
