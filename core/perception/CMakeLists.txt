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
# What the program and the locator's plugin both need: the options' checks, the region labels,
# LocatorLibraries (PCL's and FLANN's version macros alone). Compiled once for both.
add_library(decant_locator_common OBJECT src/container_locator.cpp)
target_include_directories(decant_locator_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(decant_locator_common SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(decant_locator_common
  PUBLIC decant::geometry decant::sensors opencv_core
  PRIVATE decant::raycast decant::base decant::options)
set_target_properties(decant_locator_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

decant_module(perception src/thermal_labels.cpp src/locator_loader.cpp src/liquid_detector.cpp
  $<TARGET_OBJECTS:decant_locator_common>)
target_link_libraries(decant_perception
  PUBLIC decant::geometry decant::sensors decant::calibration opencv_core
  PRIVATE decant::raycast decant::base opencv_imgproc opencv_calib3d)

# The locator's PCL code lives in a plugin, loaded with dlopen the first time a program locates a
# container (src/locator_plugin.h): a program that does not (most decant-cli commands) no longer
# pays PCL's start-up, 80 ms of binding symbols in every process. The border's build covers the
# headers whose types cross it (a container crosses by pointer, its mesh and cavity held by value).
decant_build_id(DECANT_LOCATOR_ID src/locator_plugin.h include/decant/perception/container_locator.h
  ../geometry/include/decant/geometry/container.h ../geometry/include/decant/geometry/mesh.h
  ../geometry/include/decant/geometry/cavity.h ../geometry/include/decant/geometry/mesh_io.h
  ../sensors/include/decant/sensors/camera.h)
target_compile_definitions(decant_perception PRIVATE DECANT_LOCATOR_ID="${DECANT_LOCATOR_ID}")

add_library(decant_locator_pcl MODULE src/locator_pcl.cpp $<TARGET_OBJECTS:decant_locator_common>)
target_compile_definitions(decant_locator_pcl PRIVATE DECANT_LOCATOR_ID="${DECANT_LOCATOR_ID}")
target_include_directories(decant_locator_pcl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(decant_locator_pcl
  PRIVATE decant::geometry decant::sensors decant::raycast decant::base decant::options
          opencv_core opencv_imgproc
          pcl_common pcl_filters pcl_search pcl_segmentation pcl_registration pcl_sample_consensus pcl_kdtree
          # FLANN's index, instantiated here (src/serial_kdtree.h), compresses what it saves with LZ4.
          lz4)
# Only decant_locator_plugin is exported (src/locator_plugin.map). A program that renders and
# locates has two of Embree's devices, its own and the plugin's.
decant_plugin(decant_locator_pcl decant_perception src/locator_plugin.map)
# GCC 12 reports -Warray-bounds false positives inside Eigen's SSE code as instantiated by
# PCL's registration headers; they are not in Decant's code.
set_source_files_properties(src/locator_pcl.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
