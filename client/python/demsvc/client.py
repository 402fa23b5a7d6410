"""The client: one gRPC channel to demd and a method per JobService call, answers as plain dicts.

Units are SI throughout (m, kg, s, N, degrees for angles), as in the API (proto/dem/v1/).
Messages become dicts of their field names; enums become lower-case words (a case's "state" is
"queued", "running", "succeeded", "failed" or "cancelled"); a message field that is not set is
None; an `optional` number that is not set is left out (a case's "overrides" holds only the
parameters it sets).
"""
import json
import os
import time

import grpc

from dem.v1 import case_pb2, job_pb2, job_service_pb2, job_service_pb2_grpc

JOB_STATES = ("queued", "running", "succeeded", "failed", "cancelled")
_ENDED = ("succeeded", "failed", "cancelled")


class DemError(Exception):
    """A call demd refused or could not answer: `code` is the gRPC status name
    ("INVALID_ARGUMENT", "NOT_FOUND", "UNAUTHENTICATED", "UNAVAILABLE", ...) and `details`
    demd's message, which names the bad field."""

    def __init__(self, code, details):
        super().__init__("%s: %s" % (code, details))
        self.code = code
        self.details = details


def _enum_word(enum_type, number):
    value = enum_type.values_by_number.get(number)
    if value is None:
        return number
    prefix = "JOB_STATE_" if enum_type.name == "JobState" else ""
    name = value.name[len(prefix):] if value.name.startswith(prefix) else value.name
    return name.lower()


def to_dict(msg):
    """A protobuf message as a plain dict (see the module's docstring for the rules)."""
    out = {}
    for f in msg.DESCRIPTOR.fields:
        v = getattr(msg, f.name)
        mt = f.message_type
        if mt is not None and mt.GetOptions().map_entry:
            vf = mt.fields_by_name["value"]
            out[f.name] = {k: (to_dict(x) if vf.message_type is not None else x)
                           for k, x in v.items()}
        elif f.label == f.LABEL_REPEATED:
            if mt is not None:
                out[f.name] = [to_dict(x) for x in v]
            elif f.enum_type is not None:
                out[f.name] = [_enum_word(f.enum_type, x) for x in v]
            else:
                out[f.name] = list(v)
        elif mt is not None:
            out[f.name] = to_dict(v) if msg.HasField(f.name) else None
        elif f.has_presence and not msg.HasField(f.name):
            continue
        elif f.enum_type is not None:
            out[f.name] = _enum_word(f.enum_type, v)
        else:
            out[f.name] = v
    return out


def _state_number(word):
    if word is None:
        return job_pb2.JOB_STATE_UNSPECIFIED
    if word not in JOB_STATES:
        raise ValueError("state: %r is not one of %s" % (word, ", ".join(JOB_STATES)))
    return job_pb2.JobState.Value("JOB_STATE_" + word.upper())


def _overrides(values):
    """A FlumeOverrides from {parameter: value}; an unknown name or a non-number is refused
    naming it (the ranges are demd's to check: its message names the parameter)."""
    o = case_pb2.FlumeOverrides()
    fields = case_pb2.FlumeOverrides.DESCRIPTOR.fields_by_name
    for name, value in (values or {}).items():
        if name not in fields:
            raise ValueError("overrides: unknown parameter %r (known: %s)"
                             % (name, ", ".join(sorted(fields))))
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError("overrides.%s: %r is not a number" % (name, value))
        setattr(o, name, float(value))
    return o


def _case_spec(slope_deg, stone_pct, preset, replicate, seed, overrides):
    spec = case_pb2.CaseSpec(slope_deg=float(slope_deg), stone_pct=float(stone_pct),
                             replicate=int(replicate), preset=preset or "")
    if seed is not None:
        spec.seed = int(seed)
    spec.overrides.CopyFrom(_overrides(overrides))
    return spec


def _scene_spec(scene, files, name):
    """A SceneSpec from a scene file's path (or its text, when it starts with '{') and the
    files it names: `files` ({path: bytes}) or else read from beside the scene file."""
    base = None
    if scene.lstrip().startswith("{"):
        text = scene
    else:
        with open(scene, encoding="utf-8") as f:
            text = f.read()
        base = os.path.dirname(os.path.abspath(scene))
        name = name or os.path.basename(scene)
    spec = case_pb2.SceneSpec(name=name or "", scene_json=text)
    if files is None:
        files = {}
        for path in named_files(text):
            if base is None:
                raise ValueError("the scene names %r: pass files={path: bytes} with its text"
                                 % path)
            with open(os.path.join(base, path), "rb") as f:
                files[path] = f.read()
            # The files its format reads beside it (an ESRI ASCII grid's .prj, a shapefile's
            # .shx, .dbf, .prj, .cpg), when they are there.
            stem, ext = os.path.splitext(path)
            for side in {".asc": [".prj"], ".shp": [".shx", ".dbf", ".prj", ".cpg"]}.get(
                    ext.lower(), []):
                if os.path.isfile(os.path.join(base, stem + side)):
                    with open(os.path.join(base, stem + side), "rb") as f:
                        files[stem + side] = f.read()
    for path, data in files.items():
        spec.files.add(path=path, data=bytes(data))
    return spec


def named_files(scene_text):
    """The files a scene names, as written in it (mesh walls' "stl", terrain walls' "file",
    insertion blocks' "file" and "release.polygon"): what submit_scene sends along. A text that
    is not JSON names none (demd then says what is wrong with it)."""
    try:
        doc = json.loads(scene_text)
    except ValueError:
        return []
    out = []
    if not isinstance(doc, dict):
        return out
    for w in doc.get("walls") or []:
        if isinstance(w, dict) and w.get("type") == "mesh" and isinstance(w.get("stl"), str):
            out.append(w["stl"])
        if isinstance(w, dict) and w.get("type") == "terrain" and isinstance(w.get("file"), str):
            out.append(w["file"])
    for b in doc.get("insertion") or []:
        if isinstance(b, dict) and isinstance(b.get("file"), str):
            out.append(b["file"])
        rel = b.get("release") if isinstance(b, dict) else None
        if isinstance(rel, dict) and isinstance(rel.get("polygon"), str):
            out.append(rel["polygon"])
    return list(dict.fromkeys(out))


class Client:
    """A connection to demd.

    server: "host:port" (default $DEMCTL_SERVER, else 127.0.0.1:50051, as demctl).
    token: the bearer token (default $DEMCTL_TOKEN); sent as "authorization: Bearer <token>".
    tls: True for a TLS channel; ca_file a PEM file of the roots to trust (default the system's);
    server_name the name to check in demd's certificate when it differs from the host's.
    timeout: seconds for each call that answers once (not for watch or download).
    """

    def __init__(self, server=None, token=None, tls=False, ca_file=None, server_name=None,
                 timeout=30.0):
        self.server = server or os.environ.get("DEMCTL_SERVER") or "127.0.0.1:50051"
        token = token if token is not None else os.environ.get("DEMCTL_TOKEN")
        self._metadata = (("authorization", "Bearer " + token),) if token else ()
        self.timeout = timeout
        options = []
        if tls:
            roots = None
            if ca_file:
                with open(ca_file, "rb") as f:
                    roots = f.read()
            if server_name:
                options.append(("grpc.ssl_target_name_override", server_name))
            self._channel = grpc.secure_channel(
                self.server, grpc.ssl_channel_credentials(root_certificates=roots), options)
        else:
            self._channel = grpc.insecure_channel(self.server, options)
        self._jobs = job_service_pb2_grpc.JobServiceStub(self._channel)

    def close(self):
        """Closes the channel."""
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, method, request, timeout=None):
        try:
            return getattr(self._jobs, method)(request, timeout=timeout or self.timeout,
                                               metadata=self._metadata)
        except grpc.RpcError as e:
            raise DemError(e.code().name, e.details()) from None

    # --- submitting ---
    def submit_case(self, slope_deg, stone_pct, preset="", replicate=0, seed=None,
                    overrides=None, idempotency_key=""):
        """Queues one flume case and returns it (a dict with "id", "state", ...; "existed" is
        True when `idempotency_key` was seen before with the same case).

        slope_deg: chute slope in degrees, in (0, 90); stone_pct: coarse share of the mass in %,
        in [0, 100]; preset: "paper", "standard", "medium", "quick" (demd's default when empty)
        or "tiny"; replicate: >= 0 (replicates differ by their packing seed, 1 + replicate,
        unless `seed` is given); overrides: {flume parameter: value} on top of the preset
        (docs/flume.md lists them with their units and defaults)."""
        r = self._call("SubmitCase", job_service_pb2.SubmitCaseRequest(
            spec=_case_spec(slope_deg, stone_pct, preset, replicate, seed, overrides),
            idempotency_key=idempotency_key))
        case = to_dict(r.case)
        case["existed"] = r.existed
        return case

    def submit_sweep(self, slopes_deg, stone_pcts, replicates=1, preset="", seed=None,
                     overrides=None, name="", labels=None, idempotency_key=""):
        """Queues every slope x stone content x replicate as cases of one sweep. Returns
        {"sweep": {...}, "case_ids": [...], "existed": bool}. The arguments are those of
        submit_case, for every case; name is free text and labels a {str: str} map."""
        spec = case_pb2.SweepSpec(name=name, slopes_deg=[float(v) for v in slopes_deg],
                                  stone_pcts=[float(v) for v in stone_pcts],
                                  replicates=int(replicates),
                                  base=_case_spec(0, 0, preset, 0, seed, overrides))
        for k, v in (labels or {}).items():
            spec.labels[k] = v
        r = self._call("SubmitSweep", job_service_pb2.SubmitSweepRequest(
            spec=spec, idempotency_key=idempotency_key))
        return {"sweep": to_dict(r.sweep), "case_ids": list(r.case_ids), "existed": r.existed}

    def submit_scene(self, scene, files=None, name="", idempotency_key=""):
        """Queues a scene of your own (docs/scene-format.md) as one case. `scene`: the scene
        file's path, or its JSON text. `files`: {path: bytes} of every file it names (meshes,
        imported packings), by the paths it names them by; by default they are read from
        beside the scene file. demd checks the scene with the worker's own parser and names
        the bad field. Returns {"case": {...}, "existed": bool}; the result's "scalars" are the
        run's figures (steps, times, wall loads, what sinks removed, ...)."""
        r = self._call("SubmitScene", job_service_pb2.SubmitSceneRequest(
            scene=_scene_spec(scene, files, name), idempotency_key=idempotency_key))
        return {"case": to_dict(r.case), "existed": r.existed}

    def submit_scene_sweep(self, scene, vary, replicates=None, files=None, name="",
                           idempotency_key=""):
        """Queues a scene once per combination of values of named fields, as one sweep.
        `vary`: {field path: [values]}, e.g. {"default_interaction.sliding_friction": [0.3,
        0.5]}; `replicates`: the same for fields whose values are replicates (e.g.
        {"insertion[0].seed": [1, 2, 3]}), which the statistics pool over. Values are any JSON
        value (sent as json.dumps). Returns {"sweep": {...}, "case_ids": [...], "existed"}."""
        spec = case_pb2.SweepSpec(name=name, base=case_pb2.CaseSpec(
            scene=_scene_spec(scene, files, name)))
        spec.name = spec.base.scene.name
        for table, rep in ((vary or {}, False), (replicates or {}, True)):
            for field, values in table.items():
                spec.vary.add(field=field, values=[json.dumps(v) for v in values],
                              replicates=rep)
        r = self._call("SubmitSweep", job_service_pb2.SubmitSweepRequest(
            spec=spec, idempotency_key=idempotency_key))
        return {"sweep": to_dict(r.sweep), "case_ids": list(r.case_ids), "existed": r.existed}

    # --- reading ---
    def case(self, case_id):
        """The case as stored now, with its latest progress."""
        return to_dict(self._call("GetCase", job_service_pb2.GetCaseRequest(id=case_id)))

    def sweep(self, sweep_id):
        """The sweep with its counts of cases by state."""
        return to_dict(self._call("GetSweep", job_service_pb2.GetSweepRequest(id=sweep_id)))

    def cases(self, sweep_id="", state=None):
        """Every case (of one sweep, in one state: one of JOB_STATES), all pages."""
        out, token = [], ""
        while True:
            r = self._call("ListCases", job_service_pb2.ListCasesRequest(
                sweep_id=sweep_id, state=_state_number(state), page_size=1000, page_token=token))
            out += [to_dict(c) for c in r.cases]
            token = r.next_page_token
            if not token:
                return out

    def sweeps(self):
        """Every sweep, all pages."""
        out, token = [], ""
        while True:
            r = self._call("ListSweeps", job_service_pb2.ListSweepsRequest(
                page_size=1000, page_token=token))
            out += [to_dict(s) for s in r.sweeps]
            token = r.next_page_token
            if not token:
                return out

    def result(self, case_id):
        """A succeeded case's result: {"case", "result" (the deposit's scalars, fits, bands,
        outline, series, params, ...), "artifacts" (name, size, ...)}."""
        return to_dict(self._call("GetCaseResult",
                                  job_service_pb2.GetCaseResultRequest(id=case_id)))

    def sweep_stats(self, sweep_id):
        """Per slope and stone content, the replicates' mean and spread of every scalar."""
        return to_dict(self._call("GetSweepStats",
                                  job_service_pb2.GetSweepStatsRequest(id=sweep_id)))

    def progress_history(self, case_id):
        """The case's stored progress reports, oldest first (one per 5 s of its run)."""
        r = self._call("GetProgressHistory",
                       job_service_pb2.GetProgressHistoryRequest(id=case_id))
        return [to_dict(p) for p in r.points]

    def cancel(self, job_id):
        """Cancels a case, or every unfinished case of a sweep; returns how many."""
        return self._call("Cancel", job_service_pb2.CancelRequest(id=job_id)).cancelled

    # --- following ---
    def watch(self, job_id, callback=None, timeout=None, reconnect_s=60.0):
        """Follows a case ("c-...") or a sweep ("s-...") until it has ended and returns it as
        then stored (case() or sweep()). Each change comes to callback(event) as it happens:
        {"case": the case that changed, with its progress; "sweep": the sweep, when watching
        one; "done": bool}. timeout: seconds in all (None: no limit; DemError
        DEADLINE_EXCEEDED past it). When demd goes away (a restart), the watch reconnects for
        up to reconnect_s seconds before giving up with DemError UNAVAILABLE."""
        deadline = None if timeout is None else time.monotonic() + timeout
        lost_since = None
        while True:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise DemError("DEADLINE_EXCEEDED", "watching %s: %g s passed" % (job_id, timeout))
            try:
                for ev in self._jobs.Watch(job_service_pb2.WatchRequest(id=job_id),
                                           timeout=left, metadata=self._metadata):
                    lost_since = None
                    if callback is not None:
                        callback(to_dict(ev))
                    if ev.done:
                        return self.sweep(job_id) if job_id.startswith("s-") else self.case(job_id)
                # The stream closed without "done": look, and carry on if still going.
            except grpc.RpcError as e:
                code = e.code()
                if code != grpc.StatusCode.UNAVAILABLE:
                    raise DemError(code.name, e.details()) from None
                lost_since = lost_since or time.monotonic()
                if time.monotonic() - lost_since > reconnect_s:
                    raise DemError(code.name, e.details()) from None
                time.sleep(1.0)
                continue
            now = self.sweep(job_id) if job_id.startswith("s-") else self.case(job_id)
            if now["state"] in _ENDED:
                return now

    def download(self, case_id, name, path=None):
        """One artifact of a case ("result.json", "case_series.csv", "snap_000010.vtp", ...).
        With path: written there (through path + ".part", renamed when complete) and path
        returned; else its bytes. A short or out-of-order stream is an error, not a file."""
        chunks, got, total = [], 0, None
        try:
            for c in self._jobs.DownloadArtifact(
                    job_service_pb2.DownloadArtifactRequest(case_id=case_id, name=name),
                    metadata=self._metadata):
                if c.offset != got:
                    raise DemError("DATA_LOSS", "%s of %s: chunk at %d, expected %d"
                                   % (name, case_id, c.offset, got))
                total = c.total_bytes
                chunks.append(c.data)
                got += len(c.data)
        except grpc.RpcError as e:
            raise DemError(e.code().name, e.details()) from None
        if total is not None and got != total:
            raise DemError("DATA_LOSS", "%s of %s: %d of %d bytes" % (name, case_id, got, total))
        data = b"".join(chunks)
        if path is None:
            return data
        part = path + ".part"
        with open(part, "wb") as f:
            f.write(data)
        os.replace(part, path)
        return path
