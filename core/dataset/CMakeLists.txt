find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(dataset src/catalog.cpp src/sequence.cpp src/playback.cpp src/label_layer.cpp src/label_export.cpp
  src/pour_recorder.cpp
  src/derived_files.cpp)
target_link_libraries(decant_dataset PUBLIC decant::sensors decant::robot nlohmann_json::nlohmann_json PRIVATE opencv_imgproc)
