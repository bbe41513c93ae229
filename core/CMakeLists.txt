# Decant's plugins (libtorch's, core/learning; OpenCV's imgcodecs, core/sensors; PCL's,
# core/perception), loaded with dlopen only by a program that needs them (decant/base/plugin.h),
# sit at the same place relative to the programs as built (build/bin, build/lib/<triplet>/decant)
# and as installed (/usr/bin and /usr/lib/<triplet>/decant: a private directory, which Debian's
# ldconfig does not look in, so the package has no ldconfig calls).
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

# decant_build_id(VAR HEADER...): in VAR, a plugin border's build, "<version>-<hash>": the hash of
# the headers (relative to the calling directory) whose types cross it. The program and its
# plugin are compiled with the same ID, and a plugin of another build is refused
# (decant/base/plugin.h, LoadBuiltPlugin). An edit to a header reconfigures.
function(decant_build_id var)
  set(hashes "")
  foreach(h IN LISTS ARGN)
    file(SHA256 ${CMAKE_CURRENT_SOURCE_DIR}/${h} hash)
    string(APPEND hashes ${hash})
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${h})
  endforeach()
  string(SHA256 id "${hashes}")
  string(SUBSTRING ${id} 0 16 id)
  set(${var} "${PROJECT_VERSION}-${id}" PARENT_SCOPE)
endfunction()

# decant_plugin(TARGET OWNER MAP): the MODULE library TARGET as one of Decant's plugins. It is put
# in the plugin directory beside the programs and installed to the package's, built whenever
# OWNER (the module that loads it) is, so that it is always beside the program; it exports only
# what the version script MAP (relative to the calling directory) names, and its copies of
# Decant's modules bind to themselves, never to the program's.
function(decant_plugin target owner map)
  set_target_properties(${target} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${DECANT_PLUGIN_BUILD_DIR}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${map})
  target_link_options(${target}
    PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/${map} -Wl,-Bsymbolic)
  add_dependencies(${owner} ${target})
  install(TARGETS ${target} LIBRARY DESTINATION ${DECANT_PLUGIN_INSTALL_DIR})
endfunction()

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
