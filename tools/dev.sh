#!/usr/bin/env bash
# Developer entry point: set-up, build, tests, benchmarks, demo.
#   tools/dev.sh build | test | bench [FILTER] | demo | asan [SUITE...] | fuzz [SECONDS] | format [--check]
#   Environment: DQPOSE_BUILD_DIR, DQPOSE_JOBS, DQPOSE_CMAKE_ARGS (more CMake options).
#   asan: every suite (and the fuzz corpora, replayed) built with AddressSanitizer + UBSan (GCC)
#         in build-asan, or only the suites named (dq io fusion render cli plot); fuzz: the libFuzzer targets (tests/fuzz) built with clang-16 and
#         -fsanitize=fuzzer,address,undefined in build-fuzz, each run SECONDS (default 60).
#   format: clang-format-16 -i (with .clang-format) over the project's own C++ files; --check only
#         reports the files that are not formatted (exit 1).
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
# Only `tools/dev.sh fuzz` needs these (~350 MB installed: LLVM 16, its Clang and compiler-rt with
# the libFuzzer and sanitizer runtimes); CI does not fuzz, so they stay out of PACKAGES.
FUZZ_PACKAGES=(clang-16 libclang-rt-16-dev libfuzzer-16-dev)
# Only `tools/dev.sh format` needs this; CI does not check formatting, so it stays out of PACKAGES.
FORMAT_PACKAGES=(clang-format-16)

log() { printf '[dev.sh] %s\n' "$*" >&2; }

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}" "$@"; do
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
  local gen=() extra=()
  command -v ninja >/dev/null && gen=(-G Ninja)
  # DQPOSE_CMAKE_ARGS: more CMake options for every build folder (.ci/run: -DDQPOSE_TEST_PCH=ON).
  read -ra extra <<<"${DQPOSE_CMAKE_ARGS:-}"
  # Options given (asan, fuzz, DQPOSE_CMAKE_ARGS) are applied to an existing build folder too.
  if [ ! -f "$BUILD/CMakeCache.txt" ] || [ $# -gt 0 ] || [ ${#extra[@]} -gt 0 ]; then
    cmake -S "$ROOT" -B "$BUILD" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release "$@" "${extra[@]}" >/dev/null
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

# Sanitizer options (each justified in tools/sanitizers/README.md): leak checking stays on,
# with the suppressions in tools/sanitizers/lsan.supp; every UBSan report is fatal.
sanitizer_env() {
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
  export LSAN_OPTIONS="suppressions=$ROOT/tools/sanitizers/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
}

# The targets behind each ctest label, for `tools/dev.sh asan SUITE...` (a sanitized subset).
declare -A SUITE_TARGETS=(
  [dq]="dq_tests"
  [io]="io_tests fuzz_pose_log fuzz_imu_log fuzz_timestamps fuzz_calibration"
  [fusion]="fusion_tests"
  [render]="render_tests fuzz_mesh fuzz_point_cloud fuzz_image_output"
  [cli]="cli_tests dqpose fuzz_cli_numbers"
  [plot]="plot_tests"
)

# asan: every suite; asan SUITE...: only those suites' targets and tests (CI runs `asan io`).
run_asan() {
  install_packages
  BUILD="${DQPOSE_ASAN_BUILD_DIR:-$ROOT/build-asan}"
  configure -DDQPOSE_SANITIZE=ON -DDQPOSE_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
  local targets=() labels=() suite
  for suite in "$@"; do
    [ -n "${SUITE_TARGETS[$suite]:-}" ] || { log "unknown suite '$suite' (${!SUITE_TARGETS[*]})"; return 2; }
    read -ra more <<<"${SUITE_TARGETS[$suite]}"
    targets+=("${more[@]}")
    labels+=("$suite")
  done
  if [ ${#targets[@]} -eq 0 ]; then
    cmake --build "$BUILD" -j "$JOBS"
  else
    cmake --build "$BUILD" -j "$JOBS" --target "${targets[@]}"
  fi
  sanitizer_env
  local filter=()
  [ ${#labels[@]} -eq 0 ] || filter=(-L "^($(IFS='|'; echo "${labels[*]}"))\$")
  (cd "$BUILD" && ctest --output-on-failure -j "$JOBS" --timeout 1800 "${filter[@]}")
}

run_fuzz() {
  local seconds="${1:-60}"
  install_packages "${FUZZ_PACKAGES[@]}"
  BUILD="$ROOT/build-fuzz"
  CC=clang-16 CXX=clang++-16 configure -DDQPOSE_TESTS=OFF -DDQPOSE_SANITIZE=ON -DDQPOSE_FUZZ=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo
  cmake --build "$BUILD" -j "$JOBS" --target dqpose_fuzz
  sanitizer_env
  local failed=() t name corpus
  for t in "$BUILD"/bin/fuzz_*; do
    name="$(basename "$t")"
    # New inputs go to the build folder; tests/data/fuzz/NAME (seeds and regressions) is read only.
    corpus="$BUILD/fuzz-corpus/$name"
    mkdir -p "$corpus" "$BUILD/fuzz-artifacts"
    log "fuzzing $name for ${seconds}s"
    if "$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=3072 -max_len=65536 -print_final_stats=1 \
        -artifact_prefix="$BUILD/fuzz-artifacts/$name-" "$corpus" "$ROOT/tests/data/fuzz/$name" \
        >"$BUILD/fuzz-artifacts/$name.log" 2>&1; then
      log "$name: $(grep -h 'stat::number_of_executed_units' "$BUILD/fuzz-artifacts/$name.log" | awk '{print $2}') executions, no finding"
    else
      failed+=("$name")
      log "$name: FINDING, see $BUILD/fuzz-artifacts/$name.log and $BUILD/fuzz-artifacts/$name-*"
    fi
  done
  [ ${#failed[@]} -eq 0 ] || { log "findings in: ${failed[*]}"; return 1; }
}

run_format() {
  install_packages "${FORMAT_PACKAGES[@]}"
  local files=()
  # The project's own C++ files: not tests/data, not build folders (ignored by git).
  mapfile -t files < <(git -C "$ROOT" ls-files -co --exclude-standard -- dq fusion render tools tests |
                       grep -E '\.(h|hpp|cpp|cc)$' | grep -vE '^tests/data/')
  cd "$ROOT"
  if [ "${1:-}" = "--check" ]; then
    clang-format-16 --style=file --dry-run -Werror "${files[@]}"
    log "${#files[@]} C++ files, all formatted"
  else
    clang-format-16 --style=file -i "${files[@]}"
    log "${#files[@]} C++ files formatted"
  fi
}

case "${1:-}" in
  build) build ;;
  test) run_tests ;;
  bench) shift; run_bench "${1:-}" ;;
  demo) run_demo ;;
  asan) shift; run_asan "$@" ;;
  fuzz) shift; run_fuzz "${1:-}" ;;
  format) shift; run_format "${1:-}" ;;
  *) echo "usage: tools/dev.sh build|test|bench [FILTER]|demo|asan [SUITE...]|fuzz [SECONDS]|format [--check]" >&2; exit 2 ;;
esac
