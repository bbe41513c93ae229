decant_module(geometry src/mesh.cpp src/mesh_io.cpp src/cavity.cpp src/container.cpp)
target_link_libraries(decant_geometry
  PUBLIC decant::base Eigen3::Eigen
  PRIVATE assimp::assimp nlohmann_json::nlohmann_json)
