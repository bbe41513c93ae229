decant_module(dataset src/sequence.cpp)
target_link_libraries(decant_dataset PUBLIC decant::sensors nlohmann_json::nlohmann_json PRIVATE opencv_imgcodecs)
