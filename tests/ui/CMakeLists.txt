# Widget tests: Qt Test, run offscreen.
set(CMAKE_AUTOMOC ON)
function(decant_gui_test name)
  add_executable(${name} ${ARGN})
  # The backends app/ builds and injects (the simulator; ROS when built), as decant does.
  target_link_libraries(${name} PRIVATE decant::ui decant::app_backends decant_test_support
                                        decant::options Qt6::Test)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS gui
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen;QTEST_DISABLE_STACK_DUMP=1;DECANT_TEST_OUTPUT_DIR=${PROJECT_BINARY_DIR}/test-output")
endfunction()

decant_gui_test(main_window_test main_window_test.cpp)
decant_gui_test(application_test application_test.cpp)
decant_gui_test(containers_panel_test containers_panel_test.cpp)
decant_gui_test(sequence_panel_test sequence_panel_test.cpp)
target_link_libraries(sequence_panel_test PRIVATE decant::sim)
decant_gui_test(pour_panel_test pour_panel_test.cpp)
decant_gui_test(labels_panel_test labels_panel_test.cpp)
target_link_libraries(labels_panel_test PRIVATE decant::sim opencv_imgcodecs opencv_imgproc)
decant_gui_test(labels_tools_test labels_tools_test.cpp)
target_link_libraries(labels_tools_test PRIVATE decant_test_fixtures decant::eval decant::learning opencv_imgcodecs)
decant_gui_test(labels_jobs_test labels_jobs_test.cpp)
target_link_libraries(labels_jobs_test PRIVATE decant_test_fixtures decant::eval)
decant_gui_test(calibration_panel_test calibration_panel_test.cpp)
if(DECANT_WITH_ROS)
  # Pouring on Baxter over ROS1 from the Pour tab, against decant-sim-node.
  decant_gui_test(pour_panel_ros_test pour_panel_ros_test.cpp)
  target_link_libraries(pour_panel_ros_test PRIVATE decant_test_ros)
  target_compile_definitions(pour_panel_ros_test PRIVATE
    DECANT_SIM_NODE_PATH="$<TARGET_FILE:decant-sim-node>")
  add_dependencies(pour_panel_ros_test decant-sim-node)
  set_tests_properties(pour_panel_ros_test PROPERTIES TIMEOUT 400 COST 50 RESOURCE_LOCK ros_rig)
endif()
# The 3D view needs OpenGL: it runs on the display xvfb-run gives the suite, not offscreen.
add_executable(scene_panel_test scene_panel_test.cpp)
target_link_libraries(scene_panel_test PRIVATE decant::ui decant_test_fixtures Qt6::Test)
add_test(NAME scene_panel_test COMMAND scene_panel_test)
set_tests_properties(scene_panel_test PROPERTIES LABELS gui
  ENVIRONMENT "DECANT_TEST_OUTPUT_DIR=${PROJECT_BINARY_DIR}/test-output")
decant_gui_test(dataset_panel_test dataset_panel_test.cpp)
target_link_libraries(dataset_panel_test PRIVATE decant_test_fixtures decant::eval opencv_imgcodecs)
target_link_libraries(calibration_panel_test PRIVATE decant::calibration opencv_imgcodecs)

# The application itself, offscreen: the screenshot path a user runs.
add_test(NAME decant_screenshot
  COMMAND decant --screenshot ${PROJECT_BINARY_DIR}/test-output/decant-containers.png --panel containers)
set_tests_properties(decant_screenshot PROPERTIES LABELS gui ENVIRONMENT "QT_QPA_PLATFORM=offscreen"
  PASS_REGULAR_EXPRESSION "decant-containers.png")
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-output)
# The live pour view, offscreen, a few seconds into a closed-loop pour.
add_test(NAME decant_pour_screenshot
  COMMAND decant --screenshot ${PROJECT_BINARY_DIR}/test-output/decant-pour.png --pour
          --container tan_mug --target-ml 150 --initial-ml 350 --after-frames 60
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/test-output)
set_tests_properties(decant_pour_screenshot PROPERTIES LABELS gui ENVIRONMENT "QT_QPA_PLATFORM=offscreen"
  PASS_REGULAR_EXPRESSION "decant-pour.png")

# Where no earlier run's times are (a clean clone), ctest starts the longest first (../costs.cmake).
set_tests_properties(pour_panel_test PROPERTIES COST 45)
set_tests_properties(labels_tools_test labels_jobs_test calibration_panel_test PROPERTIES COST 25)
set_tests_properties(decant_pour_screenshot dataset_panel_test PROPERTIES COST 15)

# The pour the scene view's and the labels panel's tests open, recorded (and labelled) once for
# them by a setup test of its own, and copied by each (support/shared_pours.h): two
# recordings and a labelling fewer in every run. ctest runs the setup before any of them, also
# when only one of them is asked for.
add_executable(decant_shared_pours ../support/make_shared_pours.cpp)
target_link_libraries(decant_shared_pours PRIVATE decant_test_shared_pours)
set_target_properties(decant_shared_pours PROPERTIES AUTOMOC OFF)  # no Qt in it
set(shared_pours ${PROJECT_BINARY_DIR}/test-output/shared-pours)
add_test(NAME shared_pours COMMAND decant_shared_pours ${shared_pours})
set_tests_properties(shared_pours PROPERTIES LABELS gui FIXTURES_SETUP shared_pours COST 90)
set_tests_properties(scene_panel_test labels_jobs_test labels_tools_test PROPERTIES
  FIXTURES_REQUIRED shared_pours)
target_link_libraries(scene_panel_test PRIVATE decant_test_shared_pours)
target_link_libraries(labels_jobs_test PRIVATE decant_test_shared_pours)
target_link_libraries(labels_tools_test PRIVATE decant_test_shared_pours)
set_property(TEST scene_panel_test labels_jobs_test labels_tools_test APPEND PROPERTY
  ENVIRONMENT "DECANT_SHARED_POURS=${shared_pours}")
