# Hardware interfaces and the backends that need no device library (replay, synthetic, sim).
# Shares pipeline's plain types, never its stages.
scanforge_library(NAME sf_hal DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/src/(openni2|freenect|v4l2|usb|gpiod)/"
                  DEPS sf_base sf_fixedpoint Eigen3::Eigen PNG::PNG)
target_include_directories(sf_hal PUBLIC ${PROJECT_SOURCE_DIR}/pipeline/include)

# scanforge_hal_backend(NAME DEP...): hal/src/NAME/ as the library sf_hal_NAME, built when
# SCANFORGE_WITH_<NAME> is on. Its headers stay under hal/include/hal/NAME/.
function(scanforge_hal_backend name)
  string(TOUPPER ${name} upper)
  if(NOT SCANFORGE_WITH_${upper})
    return()
  endif()
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(sf_hal_${name} STATIC ${sources})
  target_include_directories(sf_hal_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(sf_hal_${name} PUBLIC sf_hal ${ARGN})
endfunction()

scanforge_hal_backend(openni2 PkgConfig::OPENNI2)  # PrimeSense / Xtion / Carmine, .oni files
scanforge_hal_backend(freenect PkgConfig::FREENECT)  # Kinect v1, linked dynamically for fakenect
scanforge_hal_backend(v4l2 PkgConfig::LIBV4L2)  # UVC depth cameras
scanforge_hal_backend(usb PkgConfig::LIBUSB)  # USB enumeration, hotplug, reset
scanforge_hal_backend(gpiod PkgConfig::GPIOD)  # buttons and LEDs on GPIO lines
