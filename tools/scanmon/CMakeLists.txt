# scanmon, the laptop-side monitor (CONTRACTS.md): the logic is the library sf_scanmon
# (include/scanmon/, src/), unit-tested by tests/scanmon/; main.cpp only parses and runs.
scanforge_library(NAME sf_scanmon DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sf_bus sf_base PNG::PNG CLI11::CLI11)
add_executable(scanmon main.cpp)
target_link_libraries(scanmon PRIVATE sf_scanmon)
install(TARGETS scanmon)

# The network end-to-end tests (tests/e2e/test_appliance_network.cpp) run this binary and the
# chunk-dropping shim (tests/CMakeLists.txt builds it).
if(TARGET sf_e2e_tests)
  add_dependencies(sf_e2e_tests scanmon)
  target_compile_definitions(sf_e2e_tests PRIVATE SF_SCANMON_BIN="$<TARGET_FILE:scanmon>")
endif()
