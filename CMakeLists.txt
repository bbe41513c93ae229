cmake_minimum_required(VERSION 3.22)
# C is enabled because VTK's CMake config needs it for its MPI target (DESIGN.md, traps).
project(decant VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DECANT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DECANT_BUILD_GUI "Build the Qt6 application" ON)
option(DECANT_BUILD_TESTS "Build the tests" ON)
# The fuzz preset: every Decant target instrumented for libFuzzer (clang), and tests/fuzz/'s
# targets built as libFuzzer binaries (tests/fuzz/README.md).
option(DECANT_FUZZ "Build the loaders' libFuzzer targets (clang, ASan + UBSan)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/DecantWarnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# Where the shipped resources live at run time; executables also look beside themselves.
set(DECANT_RESOURCE_DIR ${PROJECT_SOURCE_DIR}/resources)

add_subdirectory(core)
if(DECANT_BUILD_GUI)
  find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets Charts Test)
  add_subdirectory(ui)
endif()
add_subdirectory(app)

if(DECANT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(DECANT_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

include(cmake/DecantPackaging.cmake)
