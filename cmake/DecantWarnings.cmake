# Warning and sanitizer flags shared by every Decant target.
add_library(decant_options INTERFACE)
add_library(decant::options ALIAS decant_options)
target_compile_options(decant_options INTERFACE -Wall -Wextra -Wpedantic)
if(DECANT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DECANT_FUZZ needs clang with libFuzzer: cmake --preset fuzz")
  endif()
  # Coverage for libFuzzer everywhere; the fuzz targets add -fsanitize=fuzzer for its main().
  target_compile_options(decant_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                  -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(decant_options INTERFACE -fsanitize=address,undefined)
  # And the usual macro for code that skips its checksums under a fuzzer (src/png_codec.cpp).
  target_compile_definitions(decant_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1
                                                      FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
elseif(DECANT_SANITIZE)
  target_compile_options(decant_options INTERFACE -fsanitize=address,undefined
                                                  -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(decant_options INTERFACE -fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting malloc's alignment and pads its own blocks; PCL's libraries,
  # built without ASan, free them as plain malloc blocks. Keep both sides on plain malloc.
  target_compile_definitions(decant_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# decant_module(NAME SOURCES... ) is a core module target `decant_NAME`, aliased `decant::NAME`,
# with its public headers under core/NAME/include.
function(decant_module name)
  add_library(decant_${name} STATIC ${ARGN})
  add_library(decant::${name} ALIAS decant_${name})
  target_include_directories(decant_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(decant_${name} PRIVATE decant::options)
  set_target_properties(decant_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
