find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(sensors src/camera.cpp)
target_link_libraries(decant_sensors PUBLIC decant::base Eigen3::Eigen opencv_core)
