# Reconstruction stages. Includes only fixedpoint/ (and its own plain types/).
scanforge_library(NAME sf_pipeline DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sf_fixedpoint Eigen3::Eigen)

# The fixed engine's scalar and SIMD bodies must round alike, bit for bit: no a * b + c fused
# into one multiply-add (GCC fuses wherever the target has FMA, as aarch64 always does; Clang
# within an expression). Every file with such a body or its per-element functions is listed.
set(sf_pipeline_no_fp_contraction
    src/fixed/icp_fast.cpp
    src/fixed/icp_fast_avx2.cpp
    src/fixed/icp_fast_neon.cpp
    src/fixed/icp_fast_downsample.cpp
    src/fixed/icp_fast_downsample_neon.cpp
    src/fixed/integrate_q15.cpp
    src/fixed/integrate_q15_avx2.cpp
    src/fixed/integrate_q15_neon.cpp
    src/fixed/maps_fast.cpp
    src/fixed/maps_fast_x86.cpp
    src/fixed/maps_fast_neon.cpp
    src/fixed/raycast_q15.cpp
    src/fixed/raycast_q15_neon.cpp)
set_property(SOURCE ${sf_pipeline_no_fp_contraction} APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=off)
# raycast_q15_neon.cpp's voxel loads are asm that the compiler is not told reads the volume
# (raycast_q15_lanes.hpp): safe only without LTO, which could move another file's stores to the
# volume past them.
set_property(SOURCE src/fixed/raycast_q15_neon.cpp APPEND PROPERTY COMPILE_OPTIONS -fno-lto)
# GCC's scheduling before register allocation starts every tap's loads of the NEON bilateral
# filter at once and then spills; the taps are independent, and the core overlaps them anyway.
set_property(SOURCE src/fixed/bilateral_u16_neon.cpp APPEND PROPERTY COMPILE_OPTIONS
             $<$<CXX_COMPILER_ID:GNU>:-fno-schedule-insns>)
