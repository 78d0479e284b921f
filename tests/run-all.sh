#!/usr/bin/env bash
# Installs what is missing, then builds and runs every test: host Release (all tests, the
# end-to-end runs on real data included), host ASan+UBSan (unit tests), host Release with every
# device backend left out (unit tests), and aarch64 under qemu-aarch64 (unit tests), then the
# libFuzzer targets over their seed corpora. Exits non-zero on the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."

jobs=${SCANFORGE_JOBS:-$(nproc)}
step() { printf '\n== %s\n' "$*"; }

step "dependencies"
bash toolchain/install-deps.sh

step "host (Release)"
cmake --preset host >/dev/null
cmake --build --preset host -j "$jobs"
ctest --preset host -j "$jobs"

step "host-asan (Debug, ASan + UBSan, unit tests)"
cmake --preset host-asan >/dev/null
cmake --build --preset host-asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS="suppressions=$PWD/tests/lsan-suppressions.txt" UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --preset host-asan -j "$jobs"

step "host-no-backends (Release, SCANFORGE_WITH_*=OFF, unit tests)"
cmake --preset host-no-backends >/dev/null
cmake --build --preset host-no-backends -j "$jobs"
ctest --preset host-no-backends -j "$jobs"

step "aarch64 (cross build, unit tests under qemu-aarch64)"
sysroot=$(bash toolchain/make-sysroot.sh)
SCANFORGE_SYSROOT="$sysroot" cmake --preset aarch64 >/dev/null
cmake --build --preset aarch64 -j "$jobs"
ctest --preset aarch64 -j "$jobs"

# CI replays the committed corpora (deterministic); SCANFORGE_FUZZ_SECONDS=N also fuzzes N s each.
step "fuzz targets (clang + libFuzzer)"
bash tests/fuzz/run-fuzzers.sh "${SCANFORGE_FUZZ_SECONDS:-0}"

step "all test suites passed"
