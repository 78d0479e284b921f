# The OpenNI2 driver plugin that shows a scanforge source (tum:, folder:, synthetic:) to
# OpenNI2 as a depth camera; tools/with-openni2-sim loads it. A shared library needs
# position-independent code, so base and hal are compiled once more here, as PIC, from their
# own source lists (sf_base and sf_hal themselves stay non-PIC for the board binary).
get_target_property(sim_base_sources sf_base SOURCES)
get_target_property(sim_hal_sources sf_hal SOURCES)
add_library(sf_hal_pic STATIC EXCLUDE_FROM_ALL ${sim_base_sources} ${sim_hal_sources})
set_target_properties(sf_hal_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(sf_hal_pic PUBLIC ${PROJECT_SOURCE_DIR}/hal/include ${PROJECT_SOURCE_DIR}/base/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/hal/src ${PROJECT_SOURCE_DIR}/base/src)
target_link_libraries(sf_hal_pic PUBLIC $<TARGET_PROPERTY:sf_hal,INTERFACE_LINK_LIBRARIES>)
target_include_directories(sf_hal_pic PUBLIC $<TARGET_PROPERTY:sf_hal,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(sf_hal_pic PUBLIC $<TARGET_PROPERTY:sf_hal,INTERFACE_COMPILE_DEFINITIONS>)

add_library(scanforge_openni2_sim SHARED driver_sim.cpp)
target_link_libraries(scanforge_openni2_sim PRIVATE sf_hal_pic PkgConfig::OPENNI2)
# Only the oniDriver* entry points are exported; scanforge's own symbols stay inside, so that
# the plugin can be loaded into a process (scanforge itself) that has its own copy of hal.
set_target_properties(scanforge_openni2_sim PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(scanforge_openni2_sim PRIVATE -Wl,--exclude-libs,ALL -Wl,-Bsymbolic -Wl,--no-undefined)

# The whole-stack tests (tests/e2e/test_openni2_sim.cpp) load it from beside the binary.
if(TARGET sf_e2e_tests)
  add_dependencies(sf_e2e_tests scanforge_openni2_sim)
endif()
