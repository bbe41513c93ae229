# The networks, on Debian's libtorch (CPU). Torch stays inside the plugin's sources: no public
# header includes it, and no program links it (below).
find_package(Torch REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(ZLIB REQUIRED)  # CRC-32 of the weights archive's entries (model_file.h)
# model.json and the configurations, without libtorch: what the fuzz targets can link (Debian's
# libtorch headers do not compile with clang-16, which libFuzzer needs).
add_library(decant_learning_config STATIC src/model_file.cpp)
target_include_directories(decant_learning_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(decant_learning_config
  PUBLIC decant::perception decant::sensors nlohmann_json::nlohmann_json opencv_core
  PRIVATE decant::base decant::options ZLIB::ZLIB)
set_target_properties(decant_learning_config PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The networks' public functions without libtorch (src/backend.h): what the programs link, and
# the plugin too.
add_library(decant_learning_api OBJECT src/networks.cpp src/network_detector.cpp
  src/training_options.cpp src/volume_input.cpp)
target_include_directories(decant_learning_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(decant_learning_api
  PUBLIC decant::perception decant::sensors nlohmann_json::nlohmann_json opencv_core
  PRIVATE decant_learning_config decant::base decant::options opencv_imgproc)
set_target_properties(decant_learning_api PROPERTIES POSITION_INDEPENDENT_CODE ON)

# libtorch itself lives in a plugin, loaded with dlopen the first time a network is made, loaded
# or trained (src/backend_loader.cpp): a program that runs none (most decant-cli commands, most
# tests) no longer pays libtorch's 0.6 s of start-up and its ~280 libraries. It sits where
# core/CMakeLists.txt puts Decant's plugins, and decant::base finds it (decant/base/plugin.h).
# The border's build: the version and a hash of the headers both sides are compiled against. A
# plugin of another build is refused rather than called with classes laid out otherwise.
decant_build_id(DECANT_BACKEND_ID src/backend.h include/decant/learning/detector_net.h
  include/decant/learning/detector_training.h include/decant/learning/volume_net.h
  include/decant/learning/volume_training.h)
decant_module(learning src/backend_loader.cpp $<TARGET_OBJECTS:decant_learning_api>)
target_compile_definitions(decant_learning PRIVATE DECANT_BACKEND_ID="${DECANT_BACKEND_ID}")
target_link_libraries(decant_learning
  PUBLIC decant::perception decant::sensors nlohmann_json::nlohmann_json opencv_core
  PRIVATE decant_learning_config decant::base opencv_imgproc)

add_library(decant_learning_torch MODULE src/checkpoint.cpp src/detector_net.cpp
  src/detector_training.cpp src/volume_net.cpp src/volume_training.cpp src/torch_backend.cpp
  $<TARGET_OBJECTS:decant_learning_api>)
target_compile_definitions(decant_learning_torch PRIVATE DECANT_BACKEND_ID="${DECANT_BACKEND_ID}")
target_include_directories(decant_learning_torch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
# torch_cpu itself, not ${TORCH_LIBRARIES}: those wrap it (and the CPU build's empty libtorch.so) in
# --no-as-needed.
target_link_libraries(decant_learning_torch
  PRIVATE decant_learning_config decant::perception decant::sensors decant::base decant::dataset
          decant::options nlohmann_json::nlohmann_json opencv_core opencv_imgproc torch_cpu)
# Only decant_learning_torch_backend is exported (src/plugin.map).
decant_plugin(decant_learning_torch decant_learning src/plugin.map)
# Torch's headers warn under -Wpedantic; they are not Decant's code.
target_include_directories(decant_learning_torch SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# Debian's libtorch headers do not compile with clang-16 in C++20 (c10::IValue is incomplete where
# c10/List.h needs it) but do in C++17; the module's public headers include no torch header, so
# the fuzz build (clang) compiles this module alone as C++17 (tests/fuzz/README.md).
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set_target_properties(decant_learning_torch PROPERTIES CXX_STANDARD 17)
endif()
