# Thin main()s: decant-cli (headless tools) and decant (the Qt6 GUI).

# The robot and camera backends, built in one place for both: the simulator, and Baxter and the
# cameras over ROS1 when this build has ROS. The GUI receives them as ui::Backends (ui/backends.h,
# a plain C++ header: no Qt here).
add_library(decant_app_backends STATIC backends/backends.cpp)
add_library(decant::app_backends ALIAS decant_app_backends)
target_include_directories(decant_app_backends PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(decant_app_backends PUBLIC decant::geometry decant::robot decant::sensors
                                                 decant::sim PRIVATE decant::base decant::options)
if(DECANT_WITH_ROS)
  target_link_libraries(decant_app_backends PRIVATE decant::ros)
  target_compile_definitions(decant_app_backends PRIVATE DECANT_HAVE_ROS=1)
endif()

add_executable(decant-cli
  cli/main.cpp
  cli/cli_support.cpp
  cli/containers_command.cpp
  cli/geometry_command.cpp
  cli/sim_command.cpp
  cli/dataset_command.cpp
  cli/perception_command.cpp
  cli/estimation_command.cpp
  cli/pour_command.cpp
  cli/learning_command.cpp
  cli/progress.cpp)
target_include_directories(decant-cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(decant-cli PRIVATE decant::app_backends decant::options decant::geometry decant::dataset decant::sim decant::calibration decant::perception decant::eval decant::engine decant::learning CLI11::CLI11
                                         nlohmann_json::nlohmann_json opencv_imgproc)
target_compile_definitions(decant-cli PRIVATE DECANT_VERSION="${PROJECT_VERSION}")
if(DECANT_WITH_ROS)
  target_link_libraries(decant-cli PRIVATE decant::ros)
  target_compile_definitions(decant-cli PRIVATE DECANT_HAVE_ROS=1)
  add_executable(decant-sim-node sim_node/main.cpp)
  target_link_libraries(decant-sim-node PRIVATE decant::options decant::sim decant::ros CLI11::CLI11)
  target_compile_definitions(decant-sim-node PRIVATE DECANT_VERSION="${PROJECT_VERSION}")
  target_include_directories(decant-sim-node PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

if(DECANT_BUILD_GUI)
  add_executable(decant gui/main.cpp)
  target_link_libraries(decant PRIVATE decant::app_backends decant::options decant::ui Qt6::Widgets)
  target_compile_definitions(decant PRIVATE DECANT_VERSION="${PROJECT_VERSION}")
endif()
