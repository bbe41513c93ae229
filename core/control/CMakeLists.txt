# The pour controllers and the safety supervisor. Pure arithmetic on estimates and joint states.
decant_module(control src/pour_controller.cpp src/safety.cpp src/stop_model.cpp)
target_link_libraries(decant_control PUBLIC decant::base)
