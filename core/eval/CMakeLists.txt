find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(eval src/pipeline.cpp)
target_link_libraries(decant_eval
  PUBLIC decant::dataset decant::estimation decant::perception decant::geometry
  PRIVATE opencv_imgproc opencv_imgcodecs)
