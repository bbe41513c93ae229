# The simulated world. Nothing in core depends on it; perception and estimation never see it.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
decant_module(sim
  src/config.cpp
  src/rig.cpp
  src/pour_physics.cpp
  src/renderer.cpp
  src/world.cpp
  src/policy.cpp
  src/record.cpp
  src/calibration_scene.cpp
  src/sim_backend.cpp
  src/closed_loop.cpp)
target_link_libraries(decant_sim
  PUBLIC decant::geometry decant::sensors decant::dataset decant::robot decant::engine nlohmann_json::nlohmann_json
  PRIVATE decant::raycast opencv_imgproc opencv_calib3d Threads::Threads)
