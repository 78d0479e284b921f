#!/usr/bin/env bash
# Installs every Debian package that the build and the tests need.
# Idempotent: prints nothing and touches no network when all are present.
set -euo pipefail

packages=(
  # host build
  build-essential cmake ninja-build pkg-config git python3
  # libraries
  libeigen3-dev libpng-dev zlib1g-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  # sensors and board I/O: OpenNI2 (+ its file driver), libfreenect (+ fakenect), V4L2, libusb, libgpiod
  libopenni2-dev libopenni2-0 libfreenect-dev libfreenect-bin libv4l-dev libusb-1.0-0-dev libgpiod-dev gpiod
  # the appliance: LCM (+ lcm-gen and lcm-logger), command HMACs, mesh compression, systemd notify
  liblcm-dev liblcm-bin libsodium-dev libzstd-dev libsystemd-dev
  # the test harness: private namespaces (unshare) and loopback set-up
  util-linux iproute2
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # fuzzing and sanitizers (clang's libFuzzer and runtimes); the source format check
  clang libclang-rt-14-dev clang-format
  # aarch64 cross build and running its tests
  crossbuild-essential-arm64 qemu-user mmdebstrap
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  if ! command -v sudo >/dev/null; then
    echo "install-deps: not root and no sudo: as root, run: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
