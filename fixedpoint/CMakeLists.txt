# Number formats (Fixed<I, F>, the Q aliases), saturating integer arithmetic and the range-weight
# LUT that the bilateral filter's tables are built from. Includes nothing of ours.
scanforge_library(NAME sf_fixedpoint DIR ${CMAKE_CURRENT_SOURCE_DIR})
