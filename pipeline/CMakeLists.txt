# Reconstruction stages. Includes only fixedpoint/ (and its own plain types/).
scanforge_library(NAME sf_pipeline DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sf_fixedpoint Eigen3::Eigen)
# raycast_q15 sets rays up one at a time (scalar path) or a vector of them at once (SIMD paths)
# from one body, and must get the same bits: no fused multiply-adds in either. No LTO: its NEON
# voxel loads are asm that the compiler is not told reads the volume (raycast_q15_lanes.hpp).
set_source_files_properties(src/fixed/raycast_q15.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-lto")
