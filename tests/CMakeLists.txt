find_package(GTest REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
include(GoogleTest)

add_library(decant_test_support STATIC support/test_support.cpp support/synthetic_meshes.cpp
  support/csv_table.cpp)
target_include_directories(decant_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(decant_test_support PUBLIC decant::geometry GTest::gtest GTest::gmock
                                            PRIVATE decant::options)
target_compile_definitions(decant_test_support PRIVATE
  DECANT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  DECANT_TEST_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources")

# fixtures.h: WriteTinySequence needs the dataset module alone (decant_test_tiny); RecordPour the
# simulator (decant_test_fixtures, which has both).
add_library(decant_test_tiny STATIC support/tiny_sequence.cpp)
target_link_libraries(decant_test_tiny PUBLIC decant_test_support decant::sensors
  PRIVATE decant::dataset opencv_imgcodecs opencv_imgproc)
add_library(decant_test_fixtures STATIC support/fixtures.cpp)
target_link_libraries(decant_test_fixtures PUBLIC decant_test_tiny
  PRIVATE decant::sim decant::dataset)
# support/shared_pours.h: the pour the GUI's tests share (tests/ui/CMakeLists.txt).
add_library(decant_test_shared_pours STATIC support/shared_pours.cpp)
target_link_libraries(decant_test_shared_pours PUBLIC decant_test_fixtures
  PRIVATE decant::eval nlohmann_json::nlohmann_json)

# Test doubles of the robot and the cameras, and the conformance suites every backend passes.
add_library(decant_test_backends STATIC support/backend_doubles.cpp support/backend_conformance.cpp)
target_link_libraries(decant_test_backends PUBLIC decant_test_support decant::robot decant::sensors
                                             PRIVATE decant::options opencv_core)

# decant_test(NAME LABEL SOURCES... [EACH_CASE suites...] [TOGETHER] [LIBS ...]) is a GoogleTest
# executable.
# Once it is built, ctest gets one test with the label per GoogleTest suite, `NAME.Suite`, that
# runs all the suite's cases in one process (support/gtest_suites.cmake): a process that links
# OpenCV takes 0.2 to 0.3 s to start (0.8 s when programs still linked libtorch), which a test
# per case paid each time. The suites named in EACH_CASE get a test per case, `Suite.Case`, for
# long cases that ctest should spread over its jobs, or cases that need a process each (roscpp
# starts once per process). With TOGETHER the other suites are one test, `NAME`, in one process:
# for executables whose suites would each pay the same start-up again (libtorch's plugin, loaded
# by the first network a process makes: 0.5 s of CPU; a suite of learning_test or stages_test
# took 0.6 to 0.9 s, mostly that).
# --as-needed: an executable loads only the libraries whose symbols it reaches (libtorch no
# executable links: the networks' plugin loads it when a network runs, core/learning).
function(decant_test name label)
  cmake_parse_arguments(ARG "TOGETHER" "" "LIBS;EACH_CASE" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE decant_test_support decant::options GTest::gtest_main ${ARG_LIBS})
  target_link_options(${name} PRIVATE LINKER:--as-needed)
  set(lister ${CMAKE_CURRENT_SOURCE_DIR}/support/gtest_suites.cmake)
  set(tests ${CMAKE_CURRENT_BINARY_DIR}/${name}_tests.cmake)
  list(JOIN ARG_EACH_CASE "," each_case)
  add_custom_command(TARGET ${name} POST_BUILD BYPRODUCTS ${tests}
    COMMAND ${CMAKE_COMMAND} -D EXE=$<TARGET_FILE:${name}> -D NAME=${name} -D OUT=${tests}
            -D LABEL=${label} -D WORKING_DIRECTORY=${CMAKE_CURRENT_BINARY_DIR}
            -D EACH_CASE=${each_case} -D TOGETHER=${ARG_TOGETHER} -P ${lister}
    VERBATIM)
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${lister})  # a new lister lists again
  set(include ${CMAKE_CURRENT_BINARY_DIR}/${name}_include.cmake)
  file(WRITE ${include} "if(EXISTS \"${tests}\")\n  include(\"${tests}\")\nelse()\n"
                        "  add_test(${name}_NOT_BUILT ${name}_NOT_BUILT)\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${include})
endfunction()

# The helpers themselves.
decant_test(support_test unit TOGETHER support/support_test.cpp)

decant_test(base_test unit TOGETHER
  core/base/allocator_test.cpp
  core/base/clock_test.cpp
  core/base/error_test.cpp
  core/base/hash_test.cpp
  core/base/json_fields_test.cpp
  core/base/number_format_test.cpp
  core/base/json_file_test.cpp
  core/base/line_fit_test.cpp
  core/base/resources_test.cpp
  core/base/staged_output_test.cpp
  core/base/version_test.cpp
  LIBS decant::base nlohmann_json::nlohmann_json)
target_compile_definitions(base_test PRIVATE DECANT_EXPECTED_VERSION="${PROJECT_VERSION}")

decant_test(sensors_test unit
  core/sensors/camera_test.cpp
  core/sensors/frame_source_test.cpp
  core/sensors/image_file_test.cpp
  core/sensors/noise_test.cpp
  core/sensors/regions_test.cpp
  core/sensors/thermal_image_test.cpp
  TOGETHER LIBS decant::sensors decant_test_backends opencv_imgcodecs nlohmann_json::nlohmann_json)
target_include_directories(sensors_test PRIVATE ${PROJECT_SOURCE_DIR}/core/sensors/src)  # png_codec.h

decant_test(raycast_test unit TOGETHER
  core/raycast/scene_test.cpp
  core/raycast/container_view_test.cpp
  LIBS decant::raycast)

# The robot interface's own checks, and the test doubles through both conformance suites.
decant_test(robot_test unit TOGETHER
  core/robot/robot_interface_test.cpp
  core/robot/backend_doubles_test.cpp
  LIBS decant::robot decant_test_backends)

decant_test(geometry_test unit TOGETHER
  core/geometry/mesh_test.cpp
  core/geometry/mesh_io_test.cpp
  core/geometry/cavity_test.cpp
  core/geometry/container_test.cpp)

# Every class of bad file the hostile probe found (issue 18), across the loaders.
decant_test(hostile_input_test unit core/base/hostile_input_test.cpp
  LIBS decant::dataset decant::geometry decant::sim decant::sensors opencv_imgcodecs
       nlohmann_json::nlohmann_json)

decant_test(dataset_test unit TOGETHER core/dataset/sequence_test.cpp core/dataset/label_layer_test.cpp
  core/dataset/playback_test.cpp
  core/dataset/derived_files_test.cpp core/dataset/pour_recorder_test.cpp
  LIBS decant::dataset decant::sim decant_test_fixtures decant_test_backends opencv_imgcodecs
       opencv_imgproc)

decant_test(sim_test unit
  core/sim/config_test.cpp
  core/sim/pour_physics_test.cpp
  core/sim/sim_backend_test.cpp
  core/sim/world_test.cpp
  LIBS decant::sim decant_test_backends opencv_imgproc)

decant_test(calibration_test unit
  core/calibration/board_test.cpp
  core/calibration/thermal_to_rgb_test.cpp
  core/calibration/coverage_test.cpp
  LIBS decant::calibration decant::sim opencv_imgproc)

decant_test(perception_test unit core/perception/perception_test.cpp
  core/perception/serial_kdtree_test.cpp
  LIBS decant::perception decant::sim opencv_imgcodecs)
# The locator's k-d tree against PCL's own: a look inside the module, at a header of its sources.
find_package(PCL 1.12 REQUIRED COMPONENTS common search kdtree)
target_include_directories(perception_test PRIVATE ${PROJECT_SOURCE_DIR}/core/perception/src)
target_include_directories(perception_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# FLANN's index compresses what it saves with LZ4.
target_link_libraries(perception_test PRIVATE pcl_common pcl_search pcl_kdtree lz4)

decant_test(estimation_test unit TOGETHER
  core/estimation/hmm_test.cpp
  core/estimation/model_based_test.cpp
  core/estimation/model_free_test.cpp
  core/estimation/outflow_test.cpp
  core/estimation/step_interpolator_test.cpp
  LIBS decant::estimation decant::perception decant::sim)

decant_test(learning_test unit core/learning/detector_net_test.cpp
  core/learning/volume_net_test.cpp
  EACH_CASE DetectorTraining VolumeTraining TOGETHER
  LIBS decant::learning decant::eval decant::perception decant_test_fixtures opencv_imgproc nlohmann_json::nlohmann_json)

# The stage registry: each choice's needs, and the stages it builds, on the shipped models.
decant_test(stages_test unit core/stages/stages_test.cpp TOGETHER
  LIBS decant::stages decant::learning)

# Evaluation's metrics against values worked by hand on inputs of a few pixels and frames, and the
# located container's cache on a short simulated pour; the pour budget from recorded files in a
# test of its own, without the networks (as the fuzz targets).
decant_test(eval_test unit TOGETHER
  core/eval/detection_test.cpp
  core/eval/pipeline_test.cpp
  core/eval/plot_test.cpp
  core/eval/located_cache_test.cpp
  LIBS decant::eval decant_test_fixtures opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
decant_test(eval_files_test unit
  core/eval/pour_budget_test.cpp
  LIBS decant_eval_files decant::dataset decant_test_tiny)

decant_test(control_test unit TOGETHER
  core/control/pour_controller_test.cpp
  core/control/safety_test.cpp
  LIBS decant::control)

decant_test(engine_test integration core/engine/engine_test.cpp EACH_CASE Engine
  LIBS decant::engine decant::sim decant::dataset decant::eval)

# The pours and recordings a case each; the Cli suite's quick commands and LearningCli (whose two
# labelled pours are made once for its three cases) a process each.
decant_test(cli_test integration app/cli_test.cpp app/sim_cli_test.cpp app/perception_cli_test.cpp app/estimation_cli_test.cpp app/pour_cli_test.cpp app/learning_cli_test.cpp
  EACH_CASE SimCli PerceptionCli EstimationCli PourCli BenchCli LIBS nlohmann_json::nlohmann_json decant::dataset decant_test_fixtures)
# A shared library that is not Decant's plugin, for NetworkPlugin's and LocatorPlugin's refusals.
find_package(ZLIB REQUIRED)
target_compile_definitions(cli_test PRIVATE DECANT_CLI_PATH="$<TARGET_FILE:decant-cli>"
                                            OTHER_LIBRARY_PATH="$<TARGET_FILE:ZLIB::ZLIB>")
add_dependencies(cli_test decant-cli)

if(DECANT_WITH_ROS)
  # A ROS master of a test's own, asked over its XML-RPC API (xmlrpcpp, through roscpp).
  add_library(decant_test_ros STATIC support/ros_master.cpp)
  target_link_libraries(decant_test_ros PUBLIC decant_test_support PRIVATE decant::ros)
  decant_test(ros_test integration ros/ros_test.cpp
    EACH_CASE BaxterMessages RosConformance RosBackend RosFaults RosBag  # roscpp once a process
    LIBS decant::ros decant::dataset decant_test_backends decant_test_tiny decant_test_ros
         nlohmann_json::nlohmann_json)
  target_compile_definitions(ros_test PRIVATE DECANT_CLI_PATH="$<TARGET_FILE:decant-cli>"
                                              DECANT_SIM_NODE_PATH="$<TARGET_FILE:decant-sim-node>")
  add_dependencies(ros_test decant-cli decant-sim-node)
  decant_test(bag_check_test unit ros/bag_check_test.cpp LIBS decant::ros decant::dataset)
endif()

if(DECANT_BUILD_GUI)
  add_subdirectory(ui)
endif()

# Where no earlier run's times are (a clean clone), ctest starts the longest tests first.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/costs.cmake)

# The loaders' fuzz targets, replaying their seeds and regression files (tests/fuzz/README.md).
add_subdirectory(fuzz)

# Benchmarks are commands, not tests: `build/bin/decant-bench-geometry`.
find_package(benchmark REQUIRED)
add_executable(decant-bench-geometry bench/geometry_bench.cpp)
target_link_libraries(decant-bench-geometry PRIVATE decant::geometry decant::options benchmark::benchmark)
add_executable(decant-bench-sim bench/sim_bench.cpp)
target_link_libraries(decant-bench-sim PRIVATE decant::sim decant::options benchmark::benchmark)
add_executable(decant-bench-estimation bench/estimation_bench.cpp)
target_link_libraries(decant-bench-estimation PRIVATE decant::estimation decant::sim decant::options benchmark::benchmark)
add_executable(decant-bench-perception bench/perception_bench.cpp)
target_link_libraries(decant-bench-perception PRIVATE decant::perception decant::sim decant_test_support decant::options benchmark::benchmark opencv_core)
add_executable(decant-bench-learning bench/learning_bench.cpp)
target_link_libraries(decant-bench-learning PRIVATE decant::learning decant::eval decant_test_fixtures decant::options benchmark::benchmark opencv_core)

# The Debian package: built, linted, unpacked and run from an empty directory (issue 18).
add_test(NAME packaging_install
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/packaging/install_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(packaging_install PROPERTIES LABELS integration TIMEOUT 300 COST 60)
