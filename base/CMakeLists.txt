# What every layer uses: Status, text quoting, the text-line reader, atomic file writes and env
# flags. Includes nothing of ours and no third-party library.
scanforge_library(NAME sf_base DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/allocation_counter\\.cpp$")

# The allocation counter replaces the global operator new and malloc: a library of its own, so
# that only the binaries that count allocations (the board binary, its tests) carry the hooks,
# and never the OpenNI2 plugin or the fuzz targets, which are linked with sf_base's sources.
add_library(sf_allocation_counter STATIC src/allocation_counter.cpp)
target_link_libraries(sf_allocation_counter PUBLIC sf_base)
