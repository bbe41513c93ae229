# The pipeline's stages built in one place, for the engine (live) and evaluation (offline).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
decant_module(stages src/stages.cpp)
target_link_libraries(decant_stages
  PUBLIC decant::estimation decant::perception decant::geometry decant::sensors opencv_core
  PRIVATE decant::learning decant::base opencv_imgproc)
