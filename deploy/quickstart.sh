#!/usr/bin/env bash
# The main job on a fresh machine: installs the dependencies, builds demsvc and runs the paper's
# flume case at slope 45 deg, stone content 30 %, `quick` preset (examples/flume_quick.json;
# about 4 minutes on 2 cores), writing out/flume_quick/: result.json (runout, width, thickness,
# area, angles, bands ...), the outline as GeoJSON, time series, ParaView snapshots.
# usage: deploy/quickstart.sh [CASE_OR_SCENE.json] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
INPUT=${1:-examples/flume_quick.json}
OUT=${2:-out/$(basename "${INPUT%.json}")}
bash deploy/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j 2 --target dem-worker
build/worker/dem-worker run "$INPUT" --out "$OUT" --threads 2
echo "outputs in $OUT: result.json, outline.geojson, case_series.csv; open $OUT/snapshots.pvd in ParaView"
