find_package(embree 3 REQUIRED)
decant_module(raycast src/scene.cpp src/container_view.cpp)
target_link_libraries(decant_raycast PUBLIC decant::geometry decant::sensors PRIVATE embree)
