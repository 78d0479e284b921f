# libFuzzer targets, one per parser of outside input, with a seed corpus each (corpus/<name>/)
# that CTest runs as a regression (label "fuzz"). clang only; tests/fuzz/run-fuzzers.sh
# configures build/fuzz, runs the corpora, then fuzzes each target for a while.
#
# The parsers are compiled again here, instrumented (coverage for libFuzzer, ASan, UBSan), rather
# than linked from the project's uninstrumented libraries:
# - sf_hal: an instrumented copy built from sf_hal's own sources, include dirs and dependencies,
#   so new backends are picked up with no edit here.
# - the TOML config: firmware/src/config.cpp alone, not sf_firmware, whose allocation counter
#   replaces malloc under clang's ASan (it tests __SANITIZE_ADDRESS__, which clang 14 does not
#   define) and then crashes at start-up. toml++ is compiled header-only into it, so its parser
#   is instrumented too (the shared library that the appliance links is not), with toml++'s own
#   assertions off (toml_asserts_off.hpp).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SCANFORGE_FUZZ needs clang: configure with CC=clang CXX=clang++ "
                      "(tests/fuzz/run-fuzzers.sh does), not ${CMAKE_CXX_COMPILER_ID}")
endif()

set(sf_fuzz_compile -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -g -O1 -UNDEBUG)
set(sf_fuzz_link -fsanitize=fuzzer,address,undefined)

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer,address,undefined)
check_cxx_source_compiles([[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
]] SF_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT SF_HAVE_LIBFUZZER)
  message(FATAL_ERROR "clang cannot link -fsanitize=fuzzer,address,undefined (Debian: apt-get install libclang-rt-14-dev)")
endif()

# A copy of one of the project's libraries: the same sources, usage requirements and
# dependencies, compiled with the fuzz instrumentation.
function(sf_fuzz_instrumented_copy lib copy)
  get_target_property(sources ${lib} SOURCES)
  get_target_property(source_dir ${lib} SOURCE_DIR)
  set(absolute_sources "")
  foreach(source IN LISTS sources)
    cmake_path(ABSOLUTE_PATH source BASE_DIRECTORY "${source_dir}")
    list(APPEND absolute_sources "${source}")
  endforeach()
  add_library(${copy} STATIC ${absolute_sources})
  foreach(property INCLUDE_DIRECTORIES COMPILE_DEFINITIONS COMPILE_OPTIONS LINK_LIBRARIES
                   INTERFACE_INCLUDE_DIRECTORIES INTERFACE_COMPILE_DEFINITIONS INTERFACE_COMPILE_OPTIONS
                   INTERFACE_LINK_LIBRARIES)
    get_target_property(value ${lib} ${property})
    if(value)
      set_property(TARGET ${copy} PROPERTY ${property} "${value}")
    endif()
  endforeach()
  target_compile_options(${copy} PRIVATE ${sf_fuzz_compile})
endfunction()

sf_fuzz_instrumented_copy(sf_hal sf_fuzz_hal)

add_library(sf_fuzz_config STATIC ${PROJECT_SOURCE_DIR}/firmware/src/config.cpp)
target_include_directories(sf_fuzz_config PUBLIC ${PROJECT_SOURCE_DIR}/firmware/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/base/include  # base/quote.hpp, header only
                           PRIVATE $<TARGET_PROPERTY:PkgConfig::TOMLPP,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(sf_fuzz_config PRIVATE TOML_HEADER_ONLY=1)
target_compile_options(sf_fuzz_config PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/toml_asserts_off.hpp)
target_link_libraries(sf_fuzz_config PUBLIC sf_pipeline sf_base)
target_compile_options(sf_fuzz_config PRIVATE ${sf_fuzz_compile})

# The command-line value parsers: one file, no dependencies.
add_library(sf_fuzz_cli_args STATIC ${PROJECT_SOURCE_DIR}/firmware/src/cli_args.cpp)
target_include_directories(sf_fuzz_cli_args PUBLIC ${PROJECT_SOURCE_DIR}/firmware/include)
target_compile_options(sf_fuzz_cli_args PRIVATE ${sf_fuzz_compile})

# The LCM bus's decoders, chunk reassembly and command checks (bus/src/), without the LCM
# connection itself (lcm_bus.cpp).
file(GLOB sf_fuzz_bus_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bus/src/*.cpp)
list(FILTER sf_fuzz_bus_sources EXCLUDE REGEX "/lcm_bus\\.cpp$")
add_library(sf_fuzz_bus STATIC ${sf_fuzz_bus_sources})
target_include_directories(sf_fuzz_bus PUBLIC ${PROJECT_SOURCE_DIR}/bus/include PRIVATE ${PROJECT_SOURCE_DIR}/bus/src)
target_link_libraries(sf_fuzz_bus PUBLIC sf_base sf_messages PkgConfig::SODIUM PkgConfig::ZSTD ZLIB::ZLIB)
target_compile_options(sf_fuzz_bus PRIVATE ${sf_fuzz_compile})

add_custom_target(sf_fuzz)

# fuzz_<name> from fuzz_<name>.cpp, and the CTest run over corpus/<name>/ that checks every seed
# still passes the target's invariants (-runs=0: run the corpus, mutate nothing, write nothing).
function(sf_fuzz_target name test_name lib)
  set(target fuzz_${name})
  add_executable(${target} fuzz_${name}.cpp)
  target_link_libraries(${target} PRIVATE ${lib})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${sf_fuzz_compile})
  target_link_options(${target} PRIVATE ${sf_fuzz_link})
  add_dependencies(sf_fuzz ${target})
  add_test(NAME FuzzCorpus.${test_name} COMMAND ${target} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(FuzzCorpus.${test_name} PROPERTIES LABELS fuzz TIMEOUT 120)
endfunction()

sf_fuzz_target(config ConfigSeedsPassInvariants sf_fuzz_config)
sf_fuzz_target(parse_double ParseDoubleSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(camera_intrinsics CameraIntrinsicsSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(pose_4x4 Pose4x4SeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(tum_trajectory TumTrajectorySeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(tum_depth_list TumDepthListSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(png_depth PngDepthSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(synthetic_uri SyntheticUriSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(cli_args CliArgsSeedsPassInvariants sf_fuzz_cli_args)
sf_fuzz_target(button_script ButtonScriptSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(flaky_uri FlakyUriSeedsPassInvariants sf_fuzz_hal)
sf_fuzz_target(lcm_status LcmStatusSeedsPassInvariants sf_fuzz_bus)
sf_fuzz_target(lcm_preview LcmPreviewSeedsPassInvariants sf_fuzz_bus)
sf_fuzz_target(lcm_mesh_chunk LcmMeshChunkSeedsPassInvariants sf_fuzz_bus)
sf_fuzz_target(lcm_command LcmCommandSeedsPassInvariants sf_fuzz_bus)
