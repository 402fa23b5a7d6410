#!/usr/bin/env bash
# Fresh-machine check: runs the README's two commands (bash deploy/test.sh, then
# bash deploy/quickstart.sh) in a clean Debian 12 container built from the local base image,
# with nothing preinstalled, and prints how long each took. Proof that no install step is
# missing. The committed tree (git archive HEAD) is what gets tested. About 25 minutes on
# 2 cores; run it by hand (it is not part of .ci/run).
# usage: deploy/fresh-machine-check.sh        (needs root; uses ../shared/tools/podman-local.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
PODMAN_LOCAL=${PODMAN_LOCAL:-$(pwd)/../shared/tools/podman-local.sh}
[ -f "$PODMAN_LOCAL" ] || PODMAN_LOCAL=/work/shared/tools/podman-local.sh
bash "$PODMAN_LOCAL" >/dev/null
export CONTAINERS_CONF=${PODMAN_LOCAL_STATE:-/var/lib/podman-local}/containers.conf
BASE=${PODMAN_LOCAL_BASE:-localhost/bookworm-base}
SNAP=$(mktemp -d)
trap 'rm -rf "$SNAP"' EXIT
git archive HEAD | tar -x -C "$SNAP"
echo "fresh-machine check: $(git describe --always --dirty) in a clean $BASE container"
podman run --rm --network host -v "$SNAP:/snapshot:ro" "$BASE" bash -c '
  set -euo pipefail
  cp -a /snapshot /work && cd /work
  t0=$(date +%s)
  bash deploy/test.sh > /tmp/test.log 2>&1 || { tail -60 /tmp/test.log; echo "deploy/test.sh FAILED"; exit 1; }
  t1=$(date +%s)
  grep -E "tests passed|tests failed" /tmp/test.log
  bash deploy/quickstart.sh > /tmp/quick.log 2>&1 || { tail -60 /tmp/quick.log; echo "deploy/quickstart.sh FAILED"; exit 1; }
  t2=$(date +%s)
  tail -14 /tmp/quick.log
  echo "fresh-machine check: deploy/test.sh $((t1 - t0)) s, deploy/quickstart.sh $((t2 - t1)) s"
'
