# libFuzzer targets for the SCIP decoder, the scene parser, the recording reader and the PLY
# reader, each with a seed corpus (corpus/NAME), run for RC_FUZZ_SECONDS each as ctest tests
# (label `fuzz`). They need clang with libFuzzer (Debian: clang-14, libclang-rt-14-dev, both in
# tools/rc's packages); without it configuring fails. RC_BUILD_FUZZERS=OFF leaves them out.
option(RC_BUILD_FUZZERS "Build and run the libFuzzer targets (needs clang)" ON)
set(RC_FUZZ_SECONDS 20 CACHE STRING "How long each fuzzer runs under ctest (s)")
if(NOT RC_BUILD_FUZZERS)
  return()
endif()
find_program(RC_CLANGXX NAMES clang++ clang++-14)
set(RC_FUZZ_OK FALSE)
if(RC_CLANGXX)
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/probe.cpp)
  file(WRITE ${probe} "#include <cstdint>\n#include <cstddef>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
  execute_process(COMMAND ${RC_CLANGXX} -fsanitize=fuzzer,address ${probe} -o ${CMAKE_CURRENT_BINARY_DIR}/probe
                  RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(probe_rc EQUAL 0)
    set(RC_FUZZ_OK TRUE)
  endif()
endif()
if(NOT RC_FUZZ_OK)
  message(FATAL_ERROR "fuzzers: no clang++ with -fsanitize=fuzzer (Debian: apt-get install clang libclang-rt-14-dev, "
                      "or tools/rc setup); configure with -DRC_BUILD_FUZZERS=OFF to build without them")
endif()
include(ExternalProject)
find_program(RC_CCACHE ccache)
ExternalProject_Add(rc_fuzzers
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/project
  BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR}/project
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${RC_CLANGXX} -DRC_ROOT=${PROJECT_SOURCE_DIR} -DCMAKE_BUILD_TYPE=
             -DCMAKE_CXX_COMPILER_LAUNCHER=${RC_CCACHE}
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON)
foreach(f scip ply scene recording)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${f})
  file(MAKE_DIRECTORY ${work})
  # New inputs go to the build tree; the seeds in the source tree are read only. A fixed seed and
  # a bounded time: the run is repeatable and never fails on the machine's speed.
  add_test(NAME fuzz_${f}
           COMMAND ${CMAKE_CURRENT_BINARY_DIR}/project/fuzz_${f} -seed=1 -max_total_time=${RC_FUZZ_SECONDS}
                   -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${f})
  set_tests_properties(fuzz_${f} PROPERTIES LABELS fuzz TIMEOUT 120)
endforeach()
