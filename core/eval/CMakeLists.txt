find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(eval src/pipeline.cpp src/detection.cpp src/volume.cpp src/plot.cpp)
# A pour's error budget from its recorded files (control.csv, frames.csv), without the networks:
# what the fuzz targets can link.
add_library(decant_eval_files STATIC src/pour_budget.cpp)
target_include_directories(decant_eval_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(decant_eval_files PUBLIC decant::dataset nlohmann_json::nlohmann_json
                                        PRIVATE decant::base decant::options)
set_target_properties(decant_eval_files PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(decant_eval
  PUBLIC decant_eval_files decant::dataset decant::estimation decant::perception decant::geometry
         decant::learning opencv_core
  PRIVATE decant::stages opencv_imgproc)
