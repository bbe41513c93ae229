# Fuzz targets for every loader a user's file reaches (tests/fuzz/README.md).
#
# One source, two builds:
#   the fuzz preset (clang-16, libFuzzer, ASan + UBSan): each target is a libFuzzer binary, and
#     ctest --preset fuzz runs each for DECANT_FUZZ_SECONDS on its corpus (scripts/fuzz.sh runs
#     them for as long as you like and tabulates the executions);
#   every other build: each target is linked with replay_main.cpp, and the suite replays its seed
#     corpus and its regression files (tests/data/fuzz/<target>/), so an input that once broke a
#     loader is tried again on every build.
set(DECANT_FUZZ_SECONDS 60 CACHE STRING "The most seconds ctest --preset fuzz runs each target")

add_library(decant_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(decant_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(decant_fuzz_support PUBLIC decant::base PRIVATE decant::options)
if(DECANT_FUZZ)
  add_custom_target(decant-fuzzers)
else()
  add_library(decant_fuzz_replay OBJECT replay_main.cpp)
endif()

# decant_fuzzer(NAME SOURCE [CORPUS dir: under corpus/, or absolute] [DICT file] [RUNS n] [LIBS ...] [DEFINES ...])
# RUNS: the executions ctest --preset fuzz makes, from seed 1, so that CI's short run is the
# same run every time (about 20 s each on 2 cores; scripts/fuzz.sh runs for as long as asked).
function(decant_fuzzer name source)
  cmake_parse_arguments(ARG "" "CORPUS;DICT;RUNS" "LIBS;DEFINES" ${ARGN})
  if(NOT ARG_RUNS)
    set(ARG_RUNS 20000)
  endif()
  if(NOT ARG_CORPUS)
    set(ARG_CORPUS ${name})
  endif()
  set(target fuzz_${name})
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE decant_fuzz_support decant::options ${ARG_LIBS})
  target_compile_definitions(${target} PRIVATE
    DECANT_FUZZ_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}" ${ARG_DEFINES})
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_CORPUS})
  if(IS_ABSOLUTE ${ARG_CORPUS})
    set(seeds ${ARG_CORPUS})
  endif()
  set(regressions ${PROJECT_SOURCE_DIR}/tests/data/fuzz/${name})
  set(inputs ${seeds})
  if(EXISTS ${regressions})
    list(APPEND inputs ${regressions})
  endif()
  if(DECANT_FUZZ)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(decant-fuzzers ${target})
    set(dict "")
    if(ARG_DICT)
      set(dict ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DICT})
    endif()
    add_test(NAME fuzz_${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${target}>
                     ${PROJECT_BINARY_DIR}/fuzz/${name} "${dict}" ${DECANT_FUZZ_SECONDS} ${inputs})
    set_tests_properties(fuzz_${name} PROPERTIES ENVIRONMENT "FUZZ_EXTRA=-runs=${ARG_RUNS} -seed=1")
    set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  else()
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:decant_fuzz_replay>)
    add_test(NAME fuzz_replay_${name} COMMAND ${target} ${inputs})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endfunction()

decant_fuzzer(meta_json fuzz_meta_json.cpp DICT json.dict LIBS decant::dataset)
decant_fuzzer(frames_csv fuzz_frames_csv.cpp RUNS 8000 LIBS decant::dataset)
decant_fuzzer(container_json fuzz_container_json.cpp DICT json.dict LIBS decant::geometry)
foreach(format obj stl ply)
  set(runs 1500)
  if(format STREQUAL obj)
    set(runs 250)  # assimp's OBJ reader is slow per file
  endif()
  decant_fuzzer(mesh_${format} fuzz_mesh.cpp RUNS ${runs} LIBS decant::geometry
                DEFINES DECANT_FUZZ_MESH_EXTENSION=".${format}")
endforeach()
decant_fuzzer(calibration_yaml fuzz_calibration_yaml.cpp LIBS decant::calibration)
decant_fuzzer(label_png fuzz_label_png.cpp RUNS 5000 LIBS decant::dataset opencv_core)
decant_fuzzer(anchors_csv fuzz_anchors_csv.cpp RUNS 8000 LIBS decant::dataset opencv_core)
decant_fuzzer(transition_json fuzz_transition_json.cpp DICT json.dict LIBS decant::estimation)
decant_fuzzer(stop_model_json fuzz_stop_model_json.cpp DICT json.dict LIBS decant::control)
decant_fuzzer(groundtruth_csv fuzz_groundtruth_csv.cpp RUNS 8000 LIBS decant::dataset)
decant_fuzzer(estimates_csv fuzz_estimates_csv.cpp RUNS 8000 LIBS decant::dataset)
decant_fuzzer(provenance_json fuzz_provenance_json.cpp DICT json.dict LIBS decant::dataset)
decant_fuzzer(control_csv fuzz_control_csv.cpp RUNS 3000 LIBS decant_eval_files)
# The model's JSON only: libtorch (the weights) does not build with clang-16 (tests/fuzz/README.md).
decant_fuzzer(model_json fuzz_model_json.cpp DICT json.dict LIBS decant_learning_config)
# The weights, through libtorch: the learning module is C++17 under clang (core/learning).
set(model_dir ${PROJECT_SOURCE_DIR}/resources/models/detector-cnn)
decant_fuzzer(weights fuzz_weights.cpp CORPUS ${model_dir} RUNS 300 LIBS decant::learning
              DEFINES DECANT_FUZZ_MODEL_DIR="${model_dir}")
# rosbag import, where the ROS backends are built (DECANT_WITH_ROS; the fuzz preset turns it on).
if(TARGET decant_ros)
  decant_fuzzer(rosbag fuzz_rosbag.cpp RUNS 1500 LIBS decant::ros)
endif()
