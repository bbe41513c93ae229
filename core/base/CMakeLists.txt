decant_module(base src/allocator.cpp src/error.cpp src/resources.cpp src/json_fields.cpp src/json_file.cpp src/version.cpp
  src/plugin.cpp src/staged_output.cpp)
target_link_libraries(decant_base PUBLIC nlohmann_json::nlohmann_json PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(decant_base PRIVATE DECANT_SOURCE_RESOURCE_DIR="${DECANT_RESOURCE_DIR}"
                                          DECANT_VERSION="${PROJECT_VERSION}"
                                          DECANT_PLUGIN_DIR_FROM_BIN="${DECANT_PLUGIN_DIR_FROM_BIN}")
