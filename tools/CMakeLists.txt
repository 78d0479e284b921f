# Host-side tools. They may use bus/, base/ and hal/'s simulated backends; they link no sensor
# library but the OpenNI2 plugin's own, and nothing on the board depends on them.
if(SCANFORGE_WITH_OPENNI2)
  add_subdirectory(openni2_sim)
endif()
add_subdirectory(scanmon)
