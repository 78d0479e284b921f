cmake_minimum_required(VERSION 3.25)
project(scanforge VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SCANFORGE_TESTS "Build the tests" ON)
option(SCANFORGE_BENCHMARKS "Build the benchmarks" ON)
option(SCANFORGE_SANITIZE "Build with ASan and UBSan" OFF)
option(SCANFORGE_FORCE_SCALAR "Use the plain scalar kernels everywhere" OFF)
option(SCANFORGE_FUZZ "Build the libFuzzer targets (clang only)" OFF)
# The device backends (hal/src/<name>/), each a library of its own; a build without one still
# runs everything else, and a source that needs it says which option to turn on.
option(SCANFORGE_WITH_OPENNI2 "PrimeSense / Xtion / Carmine cameras and .oni files (OpenNI2)" ON)
option(SCANFORGE_WITH_FREENECT "Kinect v1 (libfreenect)" ON)
option(SCANFORGE_WITH_V4L2 "UVC depth cameras (libv4l2)" ON)
option(SCANFORGE_WITH_USB "USB camera listing and wedge resets (libusb-1.0)" ON)
option(SCANFORGE_WITH_GPIOD "Buttons and LEDs on GPIO lines (libgpiod)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(SCANFORGE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/ScanforgeLibrary.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)  # CRC-32 of mesh chunks
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
if(SCANFORGE_WITH_FREENECT)  # libfreenect 0.5, linked dynamically so that fakenect can stand in
  pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET libfreenect)
endif()
if(SCANFORGE_WITH_OPENNI2)  # libopenni2-dev; Debian ships a .pc file
  pkg_check_modules(OPENNI2 REQUIRED IMPORTED_TARGET libopenni2)
endif()
if(SCANFORGE_WITH_GPIOD)  # libgpiod-dev 1.6
  pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
endif()
if(SCANFORGE_WITH_V4L2)  # libv4l-dev
  pkg_check_modules(LIBV4L2 REQUIRED IMPORTED_TARGET libv4l2)
endif()
if(SCANFORGE_WITH_USB)  # libusb-1.0-0-dev
  pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
endif()
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# The appliance: LCM 1.3 (liblcm-dev; message code from the host's lcm-gen, liblcm-bin),
# command HMACs (libsodium), mesh chunk compression (zstd), sd_notify (libsystemd).
# Found directly: Debian's lcm.pc names glib's -dev packages, which nothing of ours needs.
find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp REQUIRED)
find_library(LCM_LIBRARY lcm REQUIRED)
add_library(sf_lcm INTERFACE)
target_include_directories(sf_lcm SYSTEM INTERFACE ${LCM_INCLUDE_DIR})
target_link_libraries(sf_lcm INTERFACE ${LCM_LIBRARY})
find_program(LCM_GEN lcm-gen REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_subdirectory(base)
add_subdirectory(fixedpoint)
add_subdirectory(pipeline)
add_subdirectory(hal)
add_subdirectory(bus)
add_subdirectory(firmware)

if(SCANFORGE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Host-side tools (the OpenNI2 simulator plugin); nothing on the board depends on them. Only the
# host Release build's end-to-end tests use them, so the cross and sanitizer builds skip them.
if(NOT CMAKE_CROSSCOMPILING AND NOT SCANFORGE_SANITIZE)
  add_subdirectory(tools)
endif()
