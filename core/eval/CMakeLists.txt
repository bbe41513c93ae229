find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(eval src/pipeline.cpp src/detection.cpp src/pour_budget.cpp src/volume.cpp)
target_link_libraries(decant_eval
  PUBLIC decant::dataset decant::estimation decant::perception decant::geometry decant::learning
  PRIVATE opencv_imgproc opencv_imgcodecs)
