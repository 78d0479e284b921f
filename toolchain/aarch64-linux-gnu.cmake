# Cross build for 64-bit ARM with Debian's aarch64-linux-gnu-g++ (crossbuild-essential-arm64),
# against a Debian bookworm arm64 sysroot made by toolchain/make-sysroot.sh.
# Tests run under qemu-aarch64 through CMAKE_CROSSCOMPILING_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

if(NOT SCANFORGE_SYSROOT)
  if(DEFINED ENV{SCANFORGE_SYSROOT})
    set(SCANFORGE_SYSROOT "$ENV{SCANFORGE_SYSROOT}")
  else()
    set(SCANFORGE_SYSROOT "$ENV{HOME}/.cache/scanforge/sysroot-bookworm-arm64")
  endif()
endif()
set(SCANFORGE_SYSROOT "${SCANFORGE_SYSROOT}" CACHE PATH "Debian arm64 sysroot (toolchain/make-sysroot.sh)")
if(NOT EXISTS "${SCANFORGE_SYSROOT}/usr/include")
  message(FATAL_ERROR "no arm64 sysroot at ${SCANFORGE_SYSROOT}: run toolchain/make-sysroot.sh")
endif()

set(CMAKE_SYSROOT "${SCANFORGE_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH "${SCANFORGE_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config must read the sysroot's .pc files, not the host's.
set(ENV{PKG_CONFIG_DIR} "")
set(ENV{PKG_CONFIG_LIBDIR} "${SCANFORGE_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${SCANFORGE_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${SCANFORGE_SYSROOT}")

set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L "${SCANFORGE_SYSROOT}")
