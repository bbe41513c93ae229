find_package(embree 3 REQUIRED)
decant_module(raycast src/scene.cpp)
target_link_libraries(decant_raycast PUBLIC decant::geometry PRIVATE embree)
