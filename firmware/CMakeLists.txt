# The appliance: CLI, config, wiring of backends to the pipeline, export, run report.
scanforge_library(NAME sf_firmware DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/main\\.cpp$"
                  DEPS sf_pipeline sf_hal PkgConfig::TOMLPP nlohmann_json::nlohmann_json CLI11::CLI11)
add_executable(scanforge src/main.cpp)
target_link_libraries(scanforge PRIVATE sf_firmware)
install(TARGETS scanforge)
