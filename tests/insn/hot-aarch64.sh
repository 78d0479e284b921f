#!/usr/bin/env bash
# Where the aarch64 pipeline's instructions go, by function: sf_insn_per_frame on the clip under
# qemu-aarch64 with tests/insn/hotblocks.c, each block's instructions summed into the function
# that holds it (aarch64 binutils' addr2line), per frame. A profile, not a figure for docs/performance.md:
# count-aarch64.sh gives the exact per-frame and per-stage counts.
# usage: tests/insn/hot-aarch64.sh [ENGINE=fixed] [FRAMES=12] [TOP=25]
set -euo pipefail
cd "$(dirname "$0")/../.."

engine=${1:-fixed}
frames=${2:-12}
top=${3:-25}
sysroot=${SCANFORGE_SYSROOT:-$HOME/.cache/scanforge/sysroot-bookworm-arm64}
binary=build/aarch64/tests/sf_insn_per_frame
plugin=build/hotblocks.so
[ -x "$binary" ] || { echo "hot-aarch64: $binary is missing: cmake --build --preset aarch64 --target sf_insn_per_frame" >&2; exit 1; }
gcc -O2 -shared -fPIC -o "$plugin" tests/insn/hotblocks.c
out=$(mktemp)
env -i HOTBLOCKS_OUT="$out" qemu-aarch64 -L "$sysroot" -plugin "$plugin" "$binary" data/tum_fr1_rpy_clip "$frames" "$engine" >/dev/null 2>&1
# qemu-user maps a PIE at 0x5500000000; blocks elsewhere are shared libraries.
end=$(aarch64-linux-gnu-readelf -lW "$binary" | python3 -c '
import sys
print(max(int(f[2], 16) + int(f[5], 16) for f in (l.split() for l in sys.stdin) if f and f[0] == "LOAD"))')
python3 - "$out" "$binary" "$frames" "$top" "$end" <<'PY'
import collections, subprocess, sys
path, binary, frames, top, end = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
lines = open(path).read().split('\n')
print(lines[0], '(all frames and start-up, divided by the frame count)')
base, rows = 0x5500000000, [(int(a, 16) - 0x5500000000, int(n) * int(c)) for a, n, c in (l.split() for l in lines[1:] if l)]
inside = [(a, insns) for a, insns in rows if 0 <= a < end]
mangled = subprocess.run(['aarch64-linux-gnu-addr2line', '-f', '-e', binary] + [hex(a) for a, _ in inside],
                         capture_output=True, text=True).stdout.split('\n')[0::2]
names = subprocess.run(['c++filt', '-p'], input='\n'.join(mangled), capture_output=True, text=True).stdout.split('\n')
by_function = collections.Counter()
for (a, insns), name in zip(inside, names): by_function[name] += insns
by_function['(shared libraries: libpng, zlib, libc ...)'] = sum(insns for a, insns in rows if not 0 <= a < end)
for name, insns in by_function.most_common(top): print('%8.2f M/frame  %s' % (insns / frames / 1e6, name))
PY
rm -f "$out"
