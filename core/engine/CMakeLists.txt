# The engine: the closed loop on its own thread, over the backend interfaces.
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
decant_module(engine src/engine.cpp)
target_link_libraries(decant_engine
  PUBLIC decant::control decant::estimation decant::perception decant::robot decant::sensors
         decant::geometry decant::stages opencv_core
  PRIVATE decant::dataset opencv_imgproc Threads::Threads)
