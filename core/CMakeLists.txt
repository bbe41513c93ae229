# Decant's plugins (libtorch's, core/learning; OpenCV's imgcodecs, core/sensors), loaded with
# dlopen only by a program that needs them (decant/base/plugin.h), sit at the same place relative to the programs as
# built (build/bin, build/lib/<triplet>/decant) and as installed (/usr/bin and
# /usr/lib/<triplet>/decant: a private directory, which Debian's ldconfig does not look in, so the
# package has no ldconfig calls).
include(GNUInstallDirs)
if(CMAKE_LIBRARY_ARCHITECTURE)
  set(DECANT_PLUGIN_INSTALL_DIR lib/${CMAKE_LIBRARY_ARCHITECTURE}/decant)
else()
  set(DECANT_PLUGIN_INSTALL_DIR lib/decant)
endif()
file(RELATIVE_PATH DECANT_PLUGIN_DIR_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${DECANT_PLUGIN_INSTALL_DIR})
get_filename_component(DECANT_PLUGIN_BUILD_DIR
  ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${DECANT_PLUGIN_DIR_FROM_BIN} ABSOLUTE)

# Qt-free core modules, in dependency order. Each is one target, decant::<module>.
add_subdirectory(base)
add_subdirectory(geometry)
add_subdirectory(sensors)
add_subdirectory(raycast)
add_subdirectory(robot)
add_subdirectory(dataset)
add_subdirectory(calibration)
add_subdirectory(perception)
add_subdirectory(estimation)
add_subdirectory(learning)
add_subdirectory(control)
add_subdirectory(stages)
add_subdirectory(engine)
add_subdirectory(eval)
add_subdirectory(sim)

# The ROS1 backends, when ROS is installed (packaging/install-deps.sh installs it).
option(DECANT_WITH_ROS "Build the ROS1 backends (Baxter, image topics, rosbag)" ON)
if(DECANT_WITH_ROS)
  find_package(roscpp QUIET)
  if(roscpp_FOUND)
    add_subdirectory(ros)
  else()
    message(WARNING "roscpp not found: building without the ROS backends")
    set(DECANT_WITH_ROS OFF CACHE BOOL "" FORCE)
  endif()
endif()
