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
decant_build_id(DECANT_IMGCODECS_ID src/imgcodecs_plugin.h)
target_compile_definitions(decant_sensors PRIVATE DECANT_IMGCODECS_ID="${DECANT_IMGCODECS_ID}")
target_link_libraries(decant_sensors
  PUBLIC decant::base Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc PNG::PNG ZLIB::ZLIB PkgConfig::LIBDEFLATE)
target_include_directories(decant_sensors PRIVATE ${OpenCV_INCLUDE_DIRS})

add_library(decant_imgcodecs MODULE src/imgcodecs_plugin.cpp)
target_compile_definitions(decant_imgcodecs PRIVATE DECANT_IMGCODECS_ID="${DECANT_IMGCODECS_ID}")
target_link_libraries(decant_imgcodecs PRIVATE decant::options opencv_core opencv_imgcodecs)
decant_plugin(decant_imgcodecs decant_sensors src/imgcodecs_plugin.map)
