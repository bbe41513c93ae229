# Qt6 widgets over the core. Built with QT_NO_KEYWORDS: libtorch headers use `slots` as an
# identifier (DESIGN.md, traps), so Qt code says Q_SIGNALS, Q_SLOTS and Q_EMIT.
set(CMAKE_AUTOMOC ON)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Qt6 REQUIRED COMPONENTS OpenGL OpenGLWidgets)
# VTK for the 3D view, embedded through vtkGenericOpenGLRenderWindow in a QOpenGLWidget: Debian's
# VTK Qt module is built for Qt5 and is not used (DESIGN.md, traps).
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonTransforms FiltersSources
  FiltersGeneral RenderingCore RenderingOpenGL2 RenderingUI InteractionStyle)
add_library(decant_ui STATIC
  application.cpp
  conversions.cpp
  models/fill_curve.cpp
  models/volume_series.cpp
  models/detector_models.cpp
  widgets/fill_curve_chart.cpp
  panels/containers_panel.cpp
  panels/sequence_panel.cpp
  panels/pour_panel.cpp
  panels/labels_panel.cpp
  widgets/label_canvas.cpp
  widgets/image_view.cpp
  widgets/volume_chart.cpp
  widgets/colour_bar.cpp
  widgets/scene_view.cpp
  panels/scene_panel.cpp
  panels/calibration_panel.cpp
  panels/dataset_panel.cpp
  workers/pour_worker.cpp
  workers/train_worker.cpp
  workers/job_runner.cpp
  main_window.cpp)
add_library(decant::ui ALIAS decant_ui)
target_include_directories(decant_ui PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(decant_ui PUBLIC QT_NO_KEYWORDS)
target_link_libraries(decant_ui
  PUBLIC Qt6::Widgets Qt6::Charts Qt6::OpenGLWidgets decant::geometry decant::dataset decant::engine
         decant::learning opencv_core
  PRIVATE decant::eval
  PRIVATE decant::calibration opencv_imgproc opencv_imgcodecs opencv_calib3d
  decant::options)
target_link_libraries(decant_ui PRIVATE ${VTK_LIBRARIES})
# VTK's object factories (the OpenGL renderer behind vtkRenderer, ...) are registered at start-up.
vtk_module_autoinit(TARGETS decant_ui MODULES ${VTK_LIBRARIES})
# No simulator or ROS here: the robot and camera backends are built in app/ (app/backends) and
# injected through ui/backends.h.
