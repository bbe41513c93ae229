find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
decant_module(estimation src/estimator.cpp src/hmm.cpp src/model_based.cpp src/model_free.cpp
  src/outflow.cpp src/step_interpolator.cpp)
target_link_libraries(decant_estimation
  PUBLIC decant::base decant::geometry decant::sensors nlohmann_json::nlohmann_json opencv_core
  PRIVATE decant::raycast)
