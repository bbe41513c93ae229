find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
# Reads the calibration YAML that OpenCV writes (OpenCV's own YAML parser can loop on bad input).
find_package(yaml-cpp 0.7 REQUIRED)
decant_module(calibration src/board.cpp src/coverage.cpp src/thermal_to_rgb.cpp src/intrinsics.cpp)
target_link_libraries(decant_calibration PUBLIC decant::base opencv_core PRIVATE decant::sensors opencv_imgproc opencv_calib3d yaml-cpp)
