#!/usr/bin/env bash
# The main job on a fresh machine: installs the dependencies, builds demsvc, starts demd with
# one local worker on the embedded SQLite store (out/demd-data) and submits the paper's flume
# case at slope 45 deg, stone content 30 %, `quick` preset:
#   demctl submit --slope 45 --stone 30 --preset quick --wait
# which shows live progress and then the deposit table (about 3 minutes on 2 cores). demd
# stops at the end; its database keeps the case (demd --data out/demd-data to look again).
# usage: deploy/quickstart.sh [demctl submit options ...]   (default: the case above)
#        DEMD_PORT=50051 DEMD_DATA=out/demd-data KEEP_DEMD=1 (leave demd running)
set -euo pipefail
cd "$(dirname "$0")/.."
PORT=${DEMD_PORT:-50051}
DATA=${DEMD_DATA:-out/demd-data}
bash deploy/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j 2 --target demd dem-worker demctl
mkdir -p "$DATA"
build/server/demd --listen "127.0.0.1:$PORT" --data "$DATA" --local-workers 1 \
  --worker-threads 2 > "$DATA/demd.log" 2>&1 &
DEMD_PID=$!
stop_demd() { [ -z "${KEEP_DEMD:-}" ] && kill -TERM "$DEMD_PID" 2>/dev/null && wait "$DEMD_PID" || true; }
trap stop_demd EXIT
export DEMCTL_SERVER="127.0.0.1:$PORT"
for _ in $(seq 50); do
  build/client/demctl health > /dev/null 2>&1 && break
  kill -0 "$DEMD_PID" 2>/dev/null || { cat "$DATA/demd.log"; exit 1; }
  sleep 0.2
done
echo "demd serving on $DEMCTL_SERVER (log: $DATA/demd.log)"
if [ $# -eq 0 ]; then set -- --slope 45 --stone 30 --preset quick; fi
build/client/demctl submit "$@" --wait
echo "demd stops now; its data stays in $DATA. To look again or fetch the files:"
echo "  build/server/demd --data $DATA &   build/client/demctl fetch c-1 --out DIR"
