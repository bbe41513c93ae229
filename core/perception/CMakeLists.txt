# PCL stays inside this module's sources: its headers never reach a public header.
find_package(PCL 1.12 REQUIRED COMPONENTS common filters search segmentation registration sample_consensus kdtree)
# PCL's config hangs VTK (with its Qt5 module) on some component targets; nothing here needs it,
# and it would clash with Qt6 downstream (DESIGN.md, traps).
foreach(pcl_target pcl_features pcl_io pcl_surface pcl_2d pcl_common pcl_filters pcl_segmentation pcl_registration)
  if(TARGET ${pcl_target})
    get_target_property(links ${pcl_target} INTERFACE_LINK_LIBRARIES)
    if(links)
      list(FILTER links EXCLUDE REGEX "^VTK::")
      set_target_properties(${pcl_target} PROPERTIES INTERFACE_LINK_LIBRARIES "${links}")
    endif()
  endif()
endforeach()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)
decant_module(perception src/thermal_labels.cpp src/container_locator.cpp src/locator_loader.cpp
  src/liquid_detector.cpp)
target_link_libraries(decant_perception
  PUBLIC decant::geometry decant::sensors decant::calibration opencv_core
  PRIVATE decant::raycast decant::base opencv_imgproc opencv_calib3d)
# PCL's and FLANN's version macros (LocatorLibraries); nothing here links PCL.
target_include_directories(decant_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# The locator's PCL code lives in a plugin, loaded with dlopen the first time a program locates a
# container (src/locator_plugin.h): a program that does not (most decant-cli commands) no longer
# pays PCL's start-up, 80 ms of binding symbols in every process. It sits where
# core/CMakeLists.txt puts Decant's plugins. The border's build: the version and a hash of the
# headers whose types cross it; a plugin of another build is refused.
# (A container crosses it by pointer, with its mesh and cavity held by value.)
set(locator_headers src/locator_plugin.h include/decant/perception/container_locator.h
    ../geometry/include/decant/geometry/container.h ../geometry/include/decant/geometry/mesh.h
    ../geometry/include/decant/geometry/cavity.h ../geometry/include/decant/geometry/mesh_io.h
    ../sensors/include/decant/sensors/camera.h)
set(locator_hashes "")
foreach(h IN LISTS locator_headers)
  file(SHA256 ${CMAKE_CURRENT_SOURCE_DIR}/${h} hash)
  string(APPEND locator_hashes ${hash})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${h})
endforeach()
string(SHA256 locator_hash "${locator_hashes}")
string(SUBSTRING ${locator_hash} 0 16 locator_hash)
set(DECANT_LOCATOR_ID "${PROJECT_VERSION}-${locator_hash}")
target_compile_definitions(decant_perception PRIVATE DECANT_LOCATOR_ID="${DECANT_LOCATOR_ID}")

add_library(decant_locator_pcl MODULE src/locator_pcl.cpp src/container_locator.cpp)
target_compile_definitions(decant_locator_pcl PRIVATE DECANT_LOCATOR_ID="${DECANT_LOCATOR_ID}")
target_include_directories(decant_locator_pcl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(decant_locator_pcl
  PRIVATE decant::geometry decant::sensors decant::raycast decant::base decant::options
          opencv_core opencv_imgproc
          pcl_common pcl_filters pcl_search pcl_segmentation pcl_registration pcl_sample_consensus pcl_kdtree
          # FLANN's index, instantiated here (src/serial_kdtree.h), compresses what it saves with LZ4.
          lz4)
# Only decant_locator_plugin is exported (src/locator_plugin.map), and the plugin's copies of
# Decant's modules bind to themselves, never to the program's (a program that renders and locates
# has two of Embree's devices, one each side).
set_target_properties(decant_locator_pcl PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${DECANT_PLUGIN_BUILD_DIR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/locator_plugin.map)
target_link_options(decant_locator_pcl
  PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/locator_plugin.map -Wl,-Bsymbolic)
# Built with anything that links the module, so that the plugin is always beside the program.
add_dependencies(decant_perception decant_locator_pcl)
install(TARGETS decant_locator_pcl LIBRARY DESTINATION ${DECANT_PLUGIN_INSTALL_DIR})
# GCC 12 reports -Warray-bounds false positives inside Eigen's SSE code as instantiated by
# PCL's registration headers; they are not in Decant's code.
set_source_files_properties(src/locator_pcl.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
