# sf_bus: the LCM messages and their codecs, mesh chunks and command auth, which the board and
# the laptop tools share. Includes only base/.

# LCM message types (messages/*.lcm), generated at build time by the host's lcm-gen into
# <build>/bus/messages/scanforge/<type>.hpp: header-only C++, the same for every target.
file(GLOB lcm_types CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/messages/*.lcm)
set(lcm_out ${CMAKE_CURRENT_BINARY_DIR}/messages)
set(lcm_headers)
foreach(type_file ${lcm_types})
  get_filename_component(type_name ${type_file} NAME_WE)
  list(APPEND lcm_headers ${lcm_out}/scanforge/${type_name}.hpp)
endforeach()
add_custom_command(OUTPUT ${lcm_headers}
                   COMMAND ${LCM_GEN} -x --cpp-hpath ${lcm_out} ${lcm_types}
                   DEPENDS ${lcm_types}
                   COMMENT "lcm-gen: scanforge message types")
add_custom_target(sf_messages_gen DEPENDS ${lcm_headers})
add_library(sf_messages INTERFACE)
target_include_directories(sf_messages SYSTEM INTERFACE ${lcm_out})
target_link_libraries(sf_messages INTERFACE sf_lcm)
add_dependencies(sf_messages sf_messages_gen)

# Command HMACs (libsodium), mesh chunk compression (zstd) and CRC-32 (zlib).
scanforge_library(NAME sf_bus DIR ${CMAKE_CURRENT_SOURCE_DIR}
                  DEPS sf_base sf_messages PkgConfig::SODIUM PkgConfig::ZSTD ZLIB::ZLIB)
