# Run after a test executable is linked (cmake -P): lists its GoogleTest cases and writes OUT, a
# ctest file with one test per suite, `<exe>.<Suite>`, that runs the suite's every case in one
# process (--gtest_filter=<Suite>.*), so that the process's start-up (the loader, OpenCV's and
# libtorch's initialisers: 0.3 to 0.8 s) is paid once a suite and a suite's SetUpTestSuite runs
# once. GoogleTest's output names every case that fails, and ctest shows it on failure.
#
# Inputs: EXE (the executable), NAME (its name), OUT, LABEL, WORKING_DIRECTORY, EACH_CASE (a
# comma-separated list of suites whose cases are tests of their own, `<Suite>.<Case>`, as
# gtest_discover_tests names them: long cases that ctest should spread over its jobs), and
# TOGETHER (ON: every other suite in one process, the test `<exe>`, where the suites' start-up is
# mostly one that each would pay again, as loading libtorch's plugin: 0.5 s of CPU).
cmake_policy(VERSION 3.22)
string(REPLACE "," ";" EACH_CASE "${EACH_CASE}")
execute_process(COMMAND "${EXE}" --gtest_list_tests OUTPUT_VARIABLE listing RESULT_VARIABLE rc
                TIMEOUT 60)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${EXE} --gtest_list_tests failed (${rc}):\n${listing}")
endif()
# Parameterised cases carry a comment (`  # GetParam() = ...`); brackets in it would upset lists.
string(REGEX REPLACE "  #[^\n]*" "" listing "${listing}")
string(REPLACE ";" "\\;" listing "${listing}")
string(REPLACE "\n" ";" lines "${listing}")

set(script "")
set(suite "")
set(together "")
foreach(line IN LISTS lines)
  if(line MATCHES "^([A-Za-z_][A-Za-z0-9_/]*)\\.$")
    set(suite "${CMAKE_MATCH_1}")
    if(suite IN_LIST EACH_CASE)
      continue()
    endif()
    if(TOGETHER)
      list(APPEND together "${suite}.*")
      continue()
    endif()
    set(test "${NAME}.${suite}")
    string(APPEND script
      "add_test([==[${test}]==] \"${EXE}\" [==[--gtest_filter=${suite}.*]==])\n"
      "set_tests_properties([==[${test}]==] PROPERTIES LABELS ${LABEL}"
      " WORKING_DIRECTORY \"${WORKING_DIRECTORY}\")\n")
  elseif(line MATCHES "^  ([A-Za-z0-9_/]+)$" AND suite IN_LIST EACH_CASE)
    set(test "${suite}.${CMAKE_MATCH_1}")
    string(APPEND script
      "add_test([==[${test}]==] \"${EXE}\" [==[--gtest_filter=${test}]==])\n"
      "set_tests_properties([==[${test}]==] PROPERTIES LABELS ${LABEL}"
      " WORKING_DIRECTORY \"${WORKING_DIRECTORY}\")\n")
  endif()
endforeach()
if(together)
  list(JOIN together ":" filter)
  string(APPEND script
    "add_test([==[${NAME}]==] \"${EXE}\" [==[--gtest_filter=${filter}]==])\n"
    "set_tests_properties([==[${NAME}]==] PROPERTIES LABELS ${LABEL}"
    " WORKING_DIRECTORY \"${WORKING_DIRECTORY}\")\n")
endif()
if(script STREQUAL "")
  message(FATAL_ERROR "${EXE} lists no GoogleTest case:\n${listing}")
endif()
file(WRITE "${OUT}" "${script}")
