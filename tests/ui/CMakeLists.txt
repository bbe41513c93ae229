# Widget tests: Qt Test, run offscreen.
set(CMAKE_AUTOMOC ON)
function(decant_gui_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE decant::ui decant_test_support decant::options Qt6::Test)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS gui
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen;DECANT_TEST_OUTPUT_DIR=${PROJECT_BINARY_DIR}/test-output")
endfunction()

decant_gui_test(main_window_test main_window_test.cpp)
decant_gui_test(containers_panel_test containers_panel_test.cpp)
decant_gui_test(sequence_panel_test sequence_panel_test.cpp)
target_link_libraries(sequence_panel_test PRIVATE decant::sim)

# The application itself, offscreen: the screenshot path a user runs.
add_test(NAME decant_screenshot
  COMMAND decant --screenshot ${PROJECT_BINARY_DIR}/test-output/decant-containers.png --panel containers)
set_tests_properties(decant_screenshot PROPERTIES LABELS gui ENVIRONMENT "QT_QPA_PLATFORM=offscreen"
  PASS_REGULAR_EXPRESSION "decant-containers.png")
