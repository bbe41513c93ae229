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
decant_module(perception src/thermal_labels.cpp src/container_locator.cpp src/liquid_detector.cpp)
target_link_libraries(decant_perception
  PUBLIC decant::geometry decant::sensors decant::calibration opencv_core
  PRIVATE decant::raycast opencv_imgproc opencv_calib3d
          pcl_common pcl_filters pcl_search pcl_segmentation pcl_registration pcl_sample_consensus pcl_kdtree
          # FLANN's index, instantiated here (src/serial_kdtree.h), compresses what it saves with LZ4.
          lz4)
# GCC 12 reports -Warray-bounds false positives inside Eigen's SSE code as instantiated by
# PCL's registration headers; they are not in Decant's code.
set_source_files_properties(src/container_locator.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
