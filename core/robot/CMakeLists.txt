# The robot interface. Backends: the simulated robot (core/sim) and Baxter over ROS1 (core/ros).
decant_module(robot src/robot_interface.cpp)
target_link_libraries(decant_robot PUBLIC decant::base)
