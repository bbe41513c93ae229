find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(sensors src/camera.cpp src/thermal_image.cpp)
target_link_libraries(decant_sensors PUBLIC decant::base Eigen3::Eigen opencv_core PRIVATE opencv_imgproc)
