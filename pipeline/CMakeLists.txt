# Reconstruction stages. Includes only fixedpoint/ (and its own plain types/).
scanforge_library(NAME sf_pipeline DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sf_fixedpoint Eigen3::Eigen)
