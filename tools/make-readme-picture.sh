#!/usr/bin/env bash
# Makes docs/images/scan.png, the README's picture: the project's real clip of TUM fr1/rpy
# (data/tum_fr1_rpy_clip, 85 Kinect v1 frames of two office desks) scanned by `scanforge scan`
# and rendered by tools/render_mesh.py (python3, standard library only).
#
#   bash tools/make-readme-picture.sh [OUT.png]
#
# Needs a built scanforge: build/host/firmware/scanforge, or the binary named by $SCANFORGE_BIN
# (cmake --preset host && cmake --build --preset host --target scanforge).
set -euo pipefail
cd "$(dirname "$0")/.."

out=${1:-docs/images/scan.png}
bin=${SCANFORGE_BIN:-build/host/firmware/scanforge}
clip=data/tum_fr1_rpy_clip
if [[ ! -x $bin ]]; then
  echo "make-readme-picture: no scanforge at $bin (build it: cmake --preset host && cmake --build --preset host --target scanforge, or set SCANFORGE_BIN)" >&2
  exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The scan: the default pipeline, with a finer volume than the default room-scale one (1.6 cm
# voxels instead of 3.1 cm) placed to hold what the camera sees while it turns 95 degrees to the
# left, and depth beyond 3.5 m dropped (the walls there are mostly Kinect noise).
cat >"$work/picture.toml" <<'EOF'
[preprocess]
max_depth_m = 3.5

[volume]
resolution = 384
size_m = 6.0
truncation_m = 0.05
first_camera_at = [0.75, 0.5, 0.25]
EOF
"$bin" scan --source "tum:$clip" --config "$work/picture.toml" --mesh "$work/scan.ply" --quiet

# The mesh is in the first camera's frame, which is rolled and pitched. The world's up in that
# frame comes from the clip's motion-capture ground truth (its world's z axis points up): the
# pose nearest the first depth frame, R^T (0, 0, 1).
up=$(python3 - "$clip" <<'EOF'
import sys
clip = sys.argv[1]
first = next(float(l.split()[0]) for l in open(f"{clip}/depth.txt") if not l.startswith("#"))
poses = [list(map(float, l.split())) for l in open(f"{clip}/groundtruth.txt") if not l.startswith("#")]
_, _, _, _, x, y, z, w = min(poses, key=lambda p: abs(p[0] - first))
# Third row of the rotation matrix of the unit quaternion (x, y, z, w): world z in camera axes.
print("%.4f,%.4f,%.4f" % (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))
EOF
)

# The view: from 1.5 m above and 1 m behind the first camera, turned 55 degrees to the left
# (towards where the clip turns) and looking 50 degrees down, so that both desks show.
mkdir -p "$(dirname "$out")"
python3 tools/render_mesh.py "$work/scan.ply" "$out" --up="$up" --eye=0,0,0 --lift 1.5 --back 1.0 \
  --yaw 55 --pitch 50 --fov 110 --width 1000 --height 640 --crop
ls -l "$out"
