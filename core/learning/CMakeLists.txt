# The networks, on Debian's libtorch (CPU). Torch stays inside this module's sources: no public
# header includes it, and consumers link it through this target only.
find_package(Torch REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(ZLIB REQUIRED)  # CRC-32 of the weights archive's entries (model_file.h)
decant_module(learning src/checkpoint.cpp src/detector_net.cpp src/detector_training.cpp
  src/network_detector.cpp src/volume_net.cpp src/volume_training.cpp)
# model.json and the configurations, without libtorch: what the fuzz targets can link (Debian's
# libtorch headers do not compile with clang-16, which libFuzzer needs).
add_library(decant_learning_config STATIC src/model_file.cpp)
target_include_directories(decant_learning_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(decant_learning_config
  PUBLIC decant::perception decant::sensors nlohmann_json::nlohmann_json opencv_core
  PRIVATE decant::base decant::options ZLIB::ZLIB)
set_target_properties(decant_learning_config PROPERTIES POSITION_INDEPENDENT_CODE ON)
# torch_cpu itself, not ${TORCH_LIBRARIES}: those wrap it (and the CPU build's empty libtorch.so) in
# --no-as-needed, so that every executable that links the engine or the simulator loaded libtorch
# (0.7 s at start-up) whether or not it reached it; the tests link --as-needed.
target_link_libraries(decant_learning
  PUBLIC decant::perception decant::sensors nlohmann_json::nlohmann_json opencv_core
  PRIVATE decant_learning_config decant::base decant::dataset opencv_imgproc torch_cpu
          ${CMAKE_DL_LIBS})
# Torch's headers warn under -Wpedantic; they are not Decant's code.
target_include_directories(decant_learning SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# Debian's libtorch headers do not compile with clang-16 in C++20 (c10::IValue is incomplete where
# c10/List.h needs it) but do in C++17; the module's public headers include no torch header, so
# the fuzz build (clang) compiles this module alone as C++17 (tests/fuzz/README.md).
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set_target_properties(decant_learning PROPERTIES CXX_STANDARD 17)
endif()
