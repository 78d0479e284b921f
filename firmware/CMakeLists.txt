# The board binary: CLI, config, the source schemes, capture, the appliance and export. The only
# place backends are picked; it links them privately.
scanforge_library(NAME sf_firmware DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/main\\.cpp$" "/src/backends/"
                  DEPS sf_pipeline sf_hal sf_bus sf_allocation_counter PkgConfig::TOMLPP nlohmann_json::nlohmann_json CLI11::CLI11
                       PkgConfig::SYSTEMD)

# Each optional backend: its wiring (src/backends/NAME.cpp) and library when on, or the stubs
# that say which option to turn on (src/backends/NAME_off.cpp).
target_sources(sf_firmware PRIVATE src/backends/not_built.cpp)
foreach(backend openni2 freenect v4l2 usb gpiod)
  string(TOUPPER ${backend} upper)
  if(SCANFORGE_WITH_${upper})
    target_sources(sf_firmware PRIVATE src/backends/${backend}.cpp)
    target_link_libraries(sf_firmware PRIVATE sf_hal_${backend})
  else()
    target_sources(sf_firmware PRIVATE src/backends/${backend}_off.cpp)
  endif()
endforeach()

add_executable(scanforge src/main.cpp)
target_link_libraries(scanforge PRIVATE sf_firmware)
install(TARGETS scanforge)
install(FILES systemd/scanforge.service DESTINATION lib/systemd/system OPTIONAL)
