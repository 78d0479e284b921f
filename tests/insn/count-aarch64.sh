#!/usr/bin/env bash
# Instructions per frame of the aarch64 pipeline, counted exactly under qemu-aarch64 with
# ../shared/tools/qemu-insn (docs/performance.md): frames 2-11 of the TUM clip (the first two
# start the model), for the fixed engine's NEON path, its scalar path and the float reference.
# usage: tests/insn/count-aarch64.sh [TUM_DIR]     (needs the aarch64 build: cmake --preset aarch64)
# SCANFORGE_INSN_KERNELS=1: fixed-neon's preprocessing and tracking kernels one by one too
# (insn_per_frame.cpp, count_kernels).
set -euo pipefail
cd "$(dirname "$0")/../.."

dir=${1:-data/tum_fr1_rpy_clip}
sysroot=${SCANFORGE_SYSROOT:-$HOME/.cache/scanforge/sysroot-bookworm-arm64}
plugin=../shared/tools/qemu-insn/libinsncount.so
binary=build/aarch64/tests/sf_insn_per_frame
[ -x "$binary" ] || { echo "count-aarch64: $binary is missing: cmake --preset aarch64 && cmake --build --preset aarch64 --target sf_insn_per_frame" >&2; exit 1; }
[ -f "$plugin" ] || { echo "count-aarch64: no qemu plugin at $plugin" >&2; exit 1; }

frames=12
# One run an engine, with a mark after each stage too (insn_per_frame.cpp, kStageMarkBase): a
# frame's stage marks come before its own frame mark, so a frame's count is the sum of its marks
# and a stage's is its own mark (the median over the frames that ran it). extra: more env.
run() {  # label, engine, extra env
  local label=$1 engine=$2
  shift 2
  local log
  log=$(env -i SCANFORGE_INSN_STAGES=1 "$@" qemu-aarch64 -L "$sysroot" -plugin "$plugin" "$binary" "$dir" "$frames" "$engine" 2>&1 >/dev/null)
  # "mark <id>: <instructions since the previous mark> (total T)"; mark i+1 ends frame i.
  echo "$log" | awk -v label="$label" '
    function median(a, n,   i, j, t) {
      for (i = 1; i <= n; ++i) for (j = i + 1; j <= n; ++j) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
      return (n % 2) ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    $1 == "kernel" { kernel_name[$2 + 0] = $3; next }
    $1 == "mark" {
      id = $2; sub(":", "", id); id += 0
      if (id >= 2000000) { kernel_count[id] = $3; next }  # kernel marks (SCANFORGE_INSN_KERNELS)
      frame += $3
      if (id >= 1000000) { pending[id - 1000000] = $3; next }
      if (id >= 3 && id <= 12) {
        totals[++n] = frame
        for (s = 0; s < 4; ++s) if (s in pending) { k = ++count[s]; vals[s, k] = pending[s] }
      }
      frame = 0
      delete pending
    }
    END {
      if (n == 0) { print label ": no markers (is the plugin loaded?)"; exit 1 }
      m = median(totals, n)
      printf "%-14s median %.1f M instructions/frame over frames 2-11 (min %.1f M, max %.1f M)\n",
             label, m / 1e6, totals[1] / 1e6, totals[n] / 1e6
      split("preprocess track integrate raycast", name, " ")
      line = sprintf("%-14s stages (median M instructions)", "")
      for (s = 0; s < 4; ++s) {
        delete a
        for (k = 1; k <= count[s]; ++k) a[k] = vals[s, k]
        line = line sprintf(" %s %.1f", name[s + 1], count[s] ? median(a, count[s]) / 1e6 : 0)
      }
      print line
      for (id = 2000001; id < 2000100; ++id)
        if (id in kernel_name && kernel_name[id] !~ /^[(]/) printf "%-14s kernel %-36s %8.3f M\n", "", kernel_name[id], kernel_count[id] / 1e6
    }'
  echo "$log" | grep '^shares:' | sed 's/^/               time /'
}
kernels=()
[ "${SCANFORGE_INSN_KERNELS:-}" = 1 ] && kernels=(SCANFORGE_INSN_KERNELS=1)
run fixed-neon fixed "${kernels[@]}"
run fixed-scalar fixed SCANFORGE_FORCE_SCALAR=1
run float-ref float-ref
