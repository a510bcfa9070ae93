# libFuzzer targets, one per reader: tests/fuzz/<name>_fuzz.cpp becomes subslam_fuzz_<name>, its
# seeds are corpus/<name>/. A new reader needs only those two (see tests/fuzz/README.md).
#
# Two ways in:
#  - SUBSLAM_BUILD_FUZZERS=ON with clang as the C++ compiler: the targets are built here, with
#    AddressSanitizer and UndefinedBehaviorSanitizer, and each gets a short CTest run.
#  - a test build with another compiler (gcc): when a clang++ that links -fsanitize=fuzzer is
#    found at configure time, a clang sub-build (build/fuzz) builds them and the short runs are
#    CTest entries of this build; otherwise they are skipped with a message.
set(SUBSLAM_FUZZ_SECONDS 30 CACHE STRING "Length of each fuzzer's CTest run, seconds")
file(GLOB subslam_fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp")

function(subslam_add_fuzz_test name executable)
  add_test(NAME fuzz/${name}
    COMMAND ${CMAKE_COMMAND}
      -DFUZZER=${executable}
      -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
      -DFINDINGS=${CMAKE_CURRENT_SOURCE_DIR}/findings/${name}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/run/${name}
      -DSECONDS=${SUBSLAM_FUZZ_SECONDS}
      -P "${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake")
  set_tests_properties(fuzz/${name} PROPERTIES LABELS fuzz
    TIMEOUT 300)
endfunction()

if(SUBSLAM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SUBSLAM_BUILD_FUZZERS needs clang as the C++ compiler "
                        "(-DCMAKE_CXX_COMPILER=clang++); a gcc test build runs them through a clang sub-build")
  endif()
  set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  foreach(source IN LISTS subslam_fuzz_sources)
    get_filename_component(stem "${source}" NAME_WE)
    string(REGEX REPLACE "_fuzz$" "" name "${stem}")
    set(target subslam_fuzz_${name})
    add_executable(${target} "${source}")
    target_link_libraries(${target} PRIVATE subslam::subslam subslam_warnings)
    target_compile_options(${target} PRIVATE ${sanitizers} -g -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE ${sanitizers})
    subslam_add_fuzz_test(${name} $<TARGET_FILE:${target}>)
  endforeach()
  return()
endif()

option(SUBSLAM_FUZZ_TESTS "Short fuzzing runs in CTest when a usable clang++ is found" ON)
if(NOT SUBSLAM_BUILD_TESTS OR NOT SUBSLAM_FUZZ_TESTS)
  return()
endif()

# Configure-time check: a clang++ that compiles and links a libFuzzer target with ASan.
find_program(SUBSLAM_CLANGXX NAMES clang++ clang++-14 DOC "clang++ for the fuzz sub-build")
set(subslam_fuzz_usable OFF)
if(SUBSLAM_CLANGXX)
  set(probe_dir "${CMAKE_CURRENT_BINARY_DIR}/probe")
  file(WRITE "${probe_dir}/probe.cpp"
       "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(
    COMMAND "${SUBSLAM_CLANGXX}" -fsanitize=fuzzer,address,undefined "${probe_dir}/probe.cpp" -o "${probe_dir}/probe"
    RESULT_VARIABLE probe_result OUTPUT_QUIET ERROR_QUIET)
  if(probe_result EQUAL 0)
    set(subslam_fuzz_usable ON)
  endif()
endif()
if(NOT subslam_fuzz_usable)
  message(STATUS "subslam: no clang++ with libFuzzer (apt-get install clang libclang-rt-14-dev): fuzz tests skipped")
  return()
endif()

include(ExternalProject)
set(fuzz_build "${PROJECT_BINARY_DIR}/fuzz")
ExternalProject_Add(subslam_fuzzers
  SOURCE_DIR "${PROJECT_SOURCE_DIR}"
  BINARY_DIR "${fuzz_build}"
  CMAKE_ARGS
    -DCMAKE_CXX_COMPILER=${SUBSLAM_CLANGXX}
    -DCMAKE_BUILD_TYPE=RelWithDebInfo
    -DSUBSLAM_BUILD_FUZZERS=ON
    -DSUBSLAM_BUILD_TESTS=OFF
    -DSUBSLAM_BUILD_EXAMPLES=OFF
    -DSUBSLAM_BUILD_BENCHMARKS=OFF
    -DSUBSLAM_PYTHON=OFF
    -DSUBSLAM_WARNINGS_AS_ERRORS=${SUBSLAM_WARNINGS_AS_ERRORS}
    -DSUBSLAM_FUZZ_SECONDS=${SUBSLAM_FUZZ_SECONDS}
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON)
foreach(source IN LISTS subslam_fuzz_sources)
  get_filename_component(stem "${source}" NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name "${stem}")
  subslam_add_fuzz_test(${name} "${fuzz_build}/bin/subslam_fuzz_${name}")
endforeach()
