#!/usr/bin/env bash
# Container test: builds the image from the local Debian 12 base, starts a demd container and
# two worker containers (host networking), submits a tiny sweep with demctl from the host,
# waits for the results, restarts the demd container and checks that everything is still
# there, then removes the containers and the volume. About 6-9 minutes on 2 cores (most of
# it building the image).
#
# usage: deploy/container-test.sh [DEMCTL]     (default: build-test/client/demctl or build/...)
# Needs root (rootful podman) and ../shared/tools/podman-local.sh (or $PODMAN_LOCAL, or a
# podman already set up). Prints "container test: SKIPPED (reason)" and exits 0 when podman
# cannot be had here; exits non-zero when a check fails.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
START=$(date +%s)
skip() { echo "container test: SKIPPED ($1)"; exit 0; }

PODMAN_LOCAL=${PODMAN_LOCAL:-}
for p in "$PODMAN_LOCAL" "$ROOT/../shared/tools/podman-local.sh" /work/shared/tools/podman-local.sh; do
  if [ -n "$p" ] && [ -f "$p" ]; then PODMAN_LOCAL=$p; break; fi
done
[ "$(id -u)" -eq 0 ] || skip "needs root for rootful podman"
if [ -f "$PODMAN_LOCAL" ]; then
  bash "$PODMAN_LOCAL" >/dev/null 2>&1 || skip "podman-local.sh could not prepare podman"
  export CONTAINERS_CONF=${PODMAN_LOCAL_STATE:-/var/lib/podman-local}/containers.conf
  BASE=${PODMAN_LOCAL_BASE:-localhost/bookworm-base}
elif command -v podman >/dev/null; then
  BASE=${BASE:-debian:bookworm-slim}
else
  skip "no podman and no podman-local.sh"
fi

DEMCTL=${1:-}
for d in "$DEMCTL" build-test/client/demctl build/client/demctl; do
  if [ -n "$d" ] && [ -x "$d" ]; then DEMCTL=$(realpath "$d"); break; fi
done
[ -x "$DEMCTL" ] || { echo "container test: no demctl built (run deploy/test.sh first)"; exit 1; }

IMAGE=localhost/demsvc:test
TAG=demsvc-ctest-$$
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
SECRETS=$(mktemp -d)
cleanup() {
  podman rm -f -t 5 "$TAG-demd" "$TAG-w1" "$TAG-w2" >/dev/null 2>&1 || true
  podman volume rm -f "$TAG-data" >/dev/null 2>&1 || true
  rm -rf "$SECRETS"
}
trap cleanup EXIT
fail() {
  echo "container test: FAILED: $1"
  cat "$SECRETS/podman.log" 2>/dev/null || true
  for c in demd w1 w2; do echo "--- $TAG-$c"; podman logs --tail 30 "$TAG-$c" 2>&1 || true; done
  exit 1
}

echo "container test: building $IMAGE from $BASE"
t0=$(date +%s)
podman build --format docker --network host --build-arg BASE="$BASE" \
  --build-arg VERSION="$(git describe --always --dirty 2>/dev/null || echo unknown)" \
  -f deploy/Dockerfile -t "$IMAGE" . > "$SECRETS/build.log" 2>&1 \
  || { tail -40 "$SECRETS/build.log"; fail "image build"; }
echo "container test: image built in $(( $(date +%s) - t0 )) s ($(podman image inspect "$IMAGE" --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}'))"

CLIENT=client-$(head -c 8 /dev/urandom | od -An -tx1 | tr -d ' \n')
WORKER=worker-$(head -c 8 /dev/urandom | od -An -tx1 | tr -d ' \n')
printf 'client:%s\nworker:%s\n' "$CLIENT" "$WORKER" > "$SECRETS/tokens"
printf '%s\n' "$WORKER" > "$SECRETS/worker_token"
chmod 755 "$SECRETS"; chmod 644 "$SECRETS/tokens" "$SECRETS/worker_token"
podman volume create "$TAG-data" >/dev/null

start_demd() {
  # The image's HEALTHCHECK (demctl health) asks $DEMCTL_SERVER: this test's port. No timer
  # (no systemd here to run one); `podman healthcheck run` below runs the check itself.
  podman run -d --name "$TAG-demd" --network host -v "$TAG-data:/var/lib/demd" \
    -e DEMCTL_SERVER="127.0.0.1:$PORT" --health-interval disable \
    -v "$SECRETS:/run/secrets:ro" "$IMAGE" demd --listen "127.0.0.1:$PORT" \
    --data /var/lib/demd --tokens /run/secrets/tokens --lease-seconds 10 \
    >/dev/null 2>>"$SECRETS/podman.log"
}
export DEMCTL_SERVER=127.0.0.1:$PORT DEMCTL_TOKEN=$CLIENT
wait_health() {
  for _ in $(seq 100); do "$DEMCTL" health >/dev/null 2>&1 && return 0; sleep 0.2; done
  fail "demd did not become healthy"
}
start_demd
for w in w1 w2; do
  podman run -d --name "$TAG-$w" --network host -v "$SECRETS:/run/secrets:ro" --no-healthcheck \
    -e DEM_WORKER_TOKEN_FILE=/run/secrets/worker_token "$IMAGE" \
    dem-worker serve --server "127.0.0.1:$PORT" --threads 1 --work /tmp/dem-work >/dev/null
done
wait_health
[ "$(podman exec "$TAG-demd" id -u)" = 10001 ] || fail "demd does not run as uid 10001"
podman healthcheck run "$TAG-demd" >/dev/null || fail "the image's HEALTHCHECK fails"

SWEEP=$("$DEMCTL" sweep --slopes 30,60 --stones 0,50 --preset tiny --set total_mass_kg=8 \
  --set settle_max_time_s=1 --set max_run_time_s=1.5 --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
echo "container test: sweep $SWEEP submitted"
timeout 300 "$DEMCTL" watch "$SWEEP" 2>/dev/null || fail "the sweep did not succeed"
"$DEMCTL" results "$SWEEP" --json > "$SECRETS/before.json"
python3 - "$SECRETS/before.json" <<'PY' || fail "results before the restart"
import json, sys
r = json.load(open(sys.argv[1]))
cases = r["cases"]
assert len(cases) == 4, len(cases)
assert all(c["case"]["state"] == "JOB_STATE_SUCCEEDED" for c in cases)
workers = {c["case"]["worker_id"] for c in cases}
assert len(workers) == 2, workers   # both worker containers took cases
assert all(0.2 < c["result"]["runout_m"] < 3 for c in cases)
PY

echo "container test: restarting the demd container"
podman restart -t 20 "$TAG-demd" >/dev/null 2>>"$SECRETS/podman.log"
wait_health
# (Into a file first: with pipefail, grep -q closing the pipe early would fail the pipeline.)
podman logs "$TAG-demd" > "$SECRETS/demd.log" 2>&1
grep -q "received SIGTERM" "$SECRETS/demd.log" || fail "demd did not see SIGTERM"
grep -q "demd: stopped" "$SECRETS/demd.log" || fail "demd did not stop cleanly"
"$DEMCTL" results "$SWEEP" --json > "$SECRETS/after.json"
python3 - "$SECRETS/before.json" "$SECRETS/after.json" <<'PY' || fail "results after the restart differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
key = lambda r: [(c["case"]["id"], c["case"]["state"], c["result"]["runout_m"],
                  sorted(x["name"] for x in c["artifacts"])) for c in r["cases"]]
assert key(a) == key(b)
PY
"$DEMCTL" fetch "$SWEEP" --out "$SECRETS/fetched" >/dev/null || fail "fetch after the restart"
n=$(find "$SECRETS/fetched" -name result.json | wc -l)
[ "$n" = 4 ] || fail "fetched $n result.json files, expected 4"
echo "container test: PASSED in $(( $(date +%s) - START )) s"
