decant_module(base src/error.cpp src/resources.cpp)
target_compile_definitions(decant_base PRIVATE DECANT_SOURCE_RESOURCE_DIR="${DECANT_RESOURCE_DIR}")
