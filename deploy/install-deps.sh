#!/usr/bin/env bash
# Installs every Debian 12 package that demsvc's build, tests and benchmarks need.
# Non-interactive and idempotent: packages already present are not fetched again.
# usage: deploy/install-deps.sh [--with-peers]   (--with-peers adds LIGGGHTS for the benchmark comparison)
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
pkgs=(build-essential cmake ninja-build pkg-config
      libgrpc++-dev libgrpc-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
      libeigen3-dev libspdlog-dev libfmt-dev libsqlite3-dev sqlite3
      libgtest-dev libgmock-dev googletest libbenchmark-dev libomp-dev python3
      python3-grpcio python3-protobuf python3-yaml yamllint openssl chromium
      clang-14 libclang-rt-14-dev libgdal-dev python3-gdal)
if [ "${1:-}" = "--with-peers" ]; then pkgs+=(liggghts openmpi-bin); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages already installed"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
