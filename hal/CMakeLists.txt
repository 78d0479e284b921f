# Hardware interfaces and backends. Shares pipeline's plain types, never its stages.
scanforge_library(NAME sf_hal DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sf_fixedpoint Eigen3::Eigen PNG::PNG)
target_include_directories(sf_hal PUBLIC ${PROJECT_SOURCE_DIR}/pipeline/include)
