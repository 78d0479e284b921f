# Number formats and arithmetic. Includes nothing of ours.
scanforge_library(NAME sf_fixedpoint DIR ${CMAKE_CURRENT_SOURCE_DIR})
