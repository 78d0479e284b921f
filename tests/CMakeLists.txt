find_package(GTest REQUIRED)
include(GoogleTest)

# Test code finds ../shared/data and the project's own clip through these.
set(test_defs SF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SF_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
              SF_SCANFORGE_BIN="$<TARGET_FILE:scanforge>")

# One test binary per layer: tests/<layer>/*.cpp. Discovery runs at test time so that the
# aarch64 build lists its tests through the emulator.
# kind: one label, "unit" or "slow"; sanitizer and qemu runs leave out "slow".
# EXCLUDE regexes leave out the tests of backends this build has not got.
function(scanforge_tests layer lib kind)
  cmake_parse_arguments(ARG "" "" "EXCLUDE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  foreach(excluded ${ARG_EXCLUDE})
    list(FILTER sources EXCLUDE REGEX "${excluded}")
  endforeach()
  if(NOT sources)
    return()
  endif()
  set(target sf_${layer}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${lib} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE ${test_defs})
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} PROPERTIES LABELS ${kind})
endfunction()

scanforge_tests(base sf_base unit)
scanforge_tests(fixedpoint sf_fixedpoint unit)
scanforge_tests(pipeline sf_pipeline unit)
# hal's tests: the core's, and each built backend's (test_<backend>_*.cpp, test_<backend>.cpp).
set(hal_test_libs sf_hal)
set(backends_left_out)
foreach(backend openni2 freenect v4l2 usb gpiod)
  string(TOUPPER ${backend} upper)
  if(SCANFORGE_WITH_${upper})
    list(APPEND hal_test_libs sf_hal_${backend})
  else()
    list(APPEND backends_left_out "/test_${backend}[_.][^/]*$")
  endif()
endforeach()
scanforge_tests(hal "${hal_test_libs}" unit EXCLUDE ${backends_left_out})
scanforge_tests(bus "sf_bus;sf_allocation_counter" unit)
scanforge_tests(firmware sf_firmware unit)
# The appliance run in-process with a full 256^3 pipeline on the real clip at the sensor's 30 Hz,
# and `scanforge run` as a process: host Release only (under a sanitizer or qemu a frame takes
# seconds and the scans time out; a cross-built binary cannot be started directly).
scanforge_tests(appliance sf_firmware slow)
# End-to-end runs of whole sequences: host Release only (too slow for sanitizers and qemu).
set(e2e_left_out)
if(NOT SCANFORGE_WITH_FREENECT)
  list(APPEND e2e_left_out "/test_fakenect\\.cpp$")
endif()
if(NOT SCANFORGE_WITH_OPENNI2)
  list(APPEND e2e_left_out "/test_openni2_sim\\.cpp$")
endif()
scanforge_tests(e2e sf_firmware slow EXCLUDE ${e2e_left_out})
# test_fakenect.cpp and test_openni2_sim.cpp use their backend's classes directly.
foreach(backend freenect openni2)
  string(TOUPPER ${backend} upper)
  if(TARGET sf_e2e_tests AND SCANFORGE_WITH_${upper})
    target_link_libraries(sf_e2e_tests PRIVATE sf_hal_${backend})
  endif()
endforeach()
if(TARGET sf_e2e_tests)
  add_dependencies(sf_e2e_tests scanforge)
endif()
# test_appliance_watchdog.cpp runs `scanforge run` as systemd would.
add_dependencies(sf_appliance_tests scanforge)
# scanmon (tools/scanmon/) and the e2e tests' LD_PRELOAD shims: like tools/, host builds
# without sanitizers only (the root CMakeLists.txt adds tools/ after this file, hence no
# if(TARGET ...)).
if(NOT CMAKE_CROSSCOMPILING AND NOT SCANFORGE_SANITIZE)
  scanforge_tests(scanmon sf_scanmon unit)
  add_test(NAME Layers.ScanmonLinksNoSensorLibrary
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_no_sensor_libraries.py $<TARGET_FILE:scanmon>)
  set_tests_properties(Layers.ScanmonLinksNoSensorLibrary PROPERTIES LABELS unit)
  add_subdirectory(e2e/shims)
endif()

if(SCANFORGE_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(bench_sources)
    add_executable(sf_bench ${bench_sources})
    target_link_libraries(sf_bench PRIVATE sf_firmware benchmark::benchmark benchmark::benchmark_main)
  endif()
  # Instructions per frame under qemu-aarch64 (tests/insn/count-aarch64.sh).
  add_executable(sf_insn_per_frame ${CMAKE_CURRENT_SOURCE_DIR}/insn/insn_per_frame.cpp)
  target_link_libraries(sf_insn_per_frame PRIVATE sf_pipeline sf_hal)
endif()

if(SCANFORGE_FUZZ)
  add_subdirectory(fuzz)
endif()

# ARCHITECTURE.md's layer rules, checked on the sources themselves.
add_test(NAME Layers.IncludeRulesHold COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py)
set_tests_properties(Layers.IncludeRulesHold PROPERTIES LABELS unit)
# .clang-format, checked on every source of ours.
add_test(NAME Style.SourcesAreClangFormatted COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_format.py)
set_tests_properties(Style.SourcesAreClangFormatted PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# The docs against the tree: links, and the key and state tables against the TOML files and code.
add_test(NAME Docs.LinksAndTablesHold COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py)
set_tests_properties(Docs.LinksAndTablesHold PROPERTIES LABELS unit)
