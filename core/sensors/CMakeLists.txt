find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(sensors src/camera.cpp src/thermal_image.cpp src/frame_source.cpp src/noise.cpp
  src/image_file.cpp)
target_link_libraries(decant_sensors PUBLIC decant::base Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json PRIVATE opencv_imgproc opencv_imgcodecs)
