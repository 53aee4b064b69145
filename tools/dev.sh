#!/usr/bin/env bash
# Developer entry point: set-up, build, tests, benchmarks, demo.
#   tools/dev.sh build | test | bench [FILTER] | demo | asan
# On a fresh Debian machine, run as root, it installs the Debian packages it needs first.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${DQPOSE_BUILD_DIR:-$ROOT/build}"
JOBS="${DQPOSE_JOBS:-$(nproc)}"

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config python3
  libeigen3-dev libceres-dev libembree-dev libopenimageio-dev openimageio-tools libassimp-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libyaml-cpp-dev
  libfreetype-dev fonts-dejavu-core
  assimp-testmodels glmark2-data
  gnuplot-nox ffmpeg
  parallel munge slurmctld slurmd slurm-client
)

log() { printf '[dev.sh] %s\n' "$*" >&2; }

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    log "missing Debian packages: ${missing[*]} (run as root, or install them with apt-get)"
    return 1
  fi
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null || true
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

configure() {
  local gen=()
  command -v ninja >/dev/null && gen=(-G Ninja)
  if [ ! -f "$BUILD/CMakeCache.txt" ]; then
    cmake -S "$ROOT" -B "$BUILD" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  fi
}

build() {
  install_packages
  configure
  export CCACHE_DIR="${CCACHE_DIR:-$ROOT/.ccache}"
  cmake --build "$BUILD" -j "$JOBS"
}

run_tests() {
  build
  (cd "$BUILD" && ctest --output-on-failure -j "$JOBS" --timeout 900)
}

run_bench() {
  build
  local filter="${1:-}"
  for b in "$BUILD"/bin/bench_*; do
    [ -x "$b" ] || continue
    if [ -n "$filter" ] && [[ "$(basename "$b")" != *"$filter"* ]]; then continue; fi
    log "running $(basename "$b")"
    "$b" --benchmark_min_time=0.2
  done
}

run_demo() {
  build
  "$ROOT/tools/demo.sh" "$BUILD/bin/dqpose" "$BUILD/demo"
}

run_asan() {
  install_packages
  BUILD="$ROOT/build-asan"
  configure -DDQPOSE_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
  export CCACHE_DIR="${CCACHE_DIR:-$ROOT/.ccache}"
  cmake --build "$BUILD" -j "$JOBS"
  (cd "$BUILD" && ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure -j "$JOBS" --timeout 1800)
}

case "${1:-}" in
  build) build ;;
  test) run_tests ;;
  bench) shift; run_bench "${1:-}" ;;
  demo) run_demo ;;
  asan) run_asan ;;
  *) echo "usage: tools/dev.sh build|test|bench [FILTER]|demo|asan" >&2; exit 2 ;;
esac
