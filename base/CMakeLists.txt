# What every layer uses: Status, text quoting, the text-line reader, atomic file writes, env
# flags and the allocation counter. Includes nothing of ours and no third-party library.
scanforge_library(NAME sf_base DIR ${CMAKE_CURRENT_SOURCE_DIR})
