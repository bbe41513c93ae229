find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# PNGs are encoded and decoded here with libpng (src/png_codec.h); OpenCV's imgcodecs, which
# brings GDAL, GDCM and ~110 more libraries (0.14 s of every process's start-up), lives in a
# plugin loaded only for the other formats (src/imgcodecs_plugin.h). Nothing here links it.
decant_module(sensors src/camera.cpp src/thermal_image.cpp src/frame_source.cpp src/noise.cpp
  src/image_file.cpp src/png_codec.cpp src/png_rle.cpp)
# The depth noise's loop vectorises only where GCC may assume no floating-point trap (its
# selects); the values are the same, IEEE operation for operation (src/noise.cpp). No fused
# multiply-adds either, on a machine that has them: the noise of a model version never changes.
set_source_files_properties(src/noise.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-trapping-math;-ffp-contract=off")
# The border's build: the version and a hash of the border's header.
file(SHA256 ${CMAKE_CURRENT_SOURCE_DIR}/src/imgcodecs_plugin.h imgcodecs_hash)
string(SUBSTRING ${imgcodecs_hash} 0 16 imgcodecs_hash)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/src/imgcodecs_plugin.h)
set(DECANT_IMGCODECS_ID "${PROJECT_VERSION}-${imgcodecs_hash}")
target_compile_definitions(decant_sensors PRIVATE DECANT_IMGCODECS_ID="${DECANT_IMGCODECS_ID}")
target_link_libraries(decant_sensors
  PUBLIC decant::base Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc PNG::PNG ZLIB::ZLIB PkgConfig::LIBDEFLATE)
target_include_directories(decant_sensors PRIVATE ${OpenCV_INCLUDE_DIRS})

add_library(decant_imgcodecs MODULE src/imgcodecs_plugin.cpp)
target_compile_definitions(decant_imgcodecs PRIVATE DECANT_IMGCODECS_ID="${DECANT_IMGCODECS_ID}")
target_link_libraries(decant_imgcodecs PRIVATE decant::options opencv_core opencv_imgcodecs)
set_target_properties(decant_imgcodecs PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${DECANT_PLUGIN_BUILD_DIR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/imgcodecs_plugin.map)
target_link_options(decant_imgcodecs
  PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/imgcodecs_plugin.map)
# Built with anything that links the module, so that the plugin is always beside the program.
add_dependencies(decant_sensors decant_imgcodecs)
install(TARGETS decant_imgcodecs LIBRARY DESTINATION ${DECANT_PLUGIN_INSTALL_DIR})
