# One test binary per module (tests/<module>/*.cpp), one CTest entry per source file, so that a
# failure names its file while the build stays lean.
find_path(DOCTEST_INCLUDE_DIR NAMES doctest/doctest.h REQUIRED)

# SUBSLAM_UNIT_TESTS off leaves them out (tools/test.sh runs them under the sanitizers then).
if(SUBSLAM_UNIT_TESTS)
  add_library(subslam_doctest_main OBJECT support/doctest_main.cpp)
  target_include_directories(subslam_doctest_main SYSTEM PUBLIC "${DOCTEST_INCLUDE_DIR}")
  target_compile_features(subslam_doctest_main PUBLIC cxx_std_20)

  set(SUBSLAM_TEST_MODULES core graph solver io features place sim eval system policies)
  foreach(module IN LISTS SUBSLAM_TEST_MODULES)
    file(GLOB module_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp")
    if(NOT module_sources)
      continue()
    endif()
    set(target subslam_tests_${module})
    add_executable(${target} ${module_sources} $<TARGET_OBJECTS:subslam_doctest_main>)
    # Every source of a module parses the same heavy headers and instantiates the same templates
    # (System<DefaultPolicies>, the solver): compiled four to a translation unit, a module costs
    # about half the CPU time (docs/reliability.md, "CI time"). Helpers shared by two test files
    # live in a header (tests/support/, tests/<module>/*.hpp), never twice in anonymous namespaces.
    if(SUBSLAM_UNITY_TESTS)
      set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
    endif()
    target_link_libraries(${target} PRIVATE subslam::subslam subslam_warnings)
    if(module STREQUAL "system")
      target_link_libraries(${target} PRIVATE subslam_default_system)
    endif()
    target_include_directories(${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
    target_include_directories(${target} SYSTEM PRIVATE "${DOCTEST_INCLUDE_DIR}")
    target_compile_definitions(${target} PRIVATE
      SUBSLAM_SHARED_DATA_DIR="${SUBSLAM_SHARED_DATA_DIR}"
      SUBSLAM_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
      SUBSLAM_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
    foreach(source IN LISTS module_sources)
      get_filename_component(stem "${source}" NAME_WE)
      get_filename_component(name "${source}" NAME)
      add_test(NAME ${module}/${stem} COMMAND ${target} "--source-file=*${module}/${name}")
    endforeach()
  endforeach()
  # The video test leaves room.avi, its camera and ground truth for examples/run_video.
  set_tests_properties(io/video_source_test PROPERTIES FIXTURES_SETUP room_video)
  # The longest entries (seconds under ASan, session 13) start first, so that a parallel run
  # does not end on one of them alone; CTest orders by COST until it has timings of its own.
  foreach(entry IN ITEMS system/synthetic_test=210 system/map_kill_test=150 system/flow_odometry_test=94
                         system/relocalizer_test=82 io/atomic_write_test=78 system/system_test=54)
    string(REPLACE "=" ";" name_and_cost "${entry}")
    list(GET name_and_cost 0 name)
    list(GET name_and_cost 1 cost)
    set_tests_properties(${name} PROPERTIES COST ${cost})
  endforeach()
endif()

# Policies that break their concept must not compile, and the diagnostic must name the concept
# (tests/policies/must_fail/*.cpp, each with an "// expect: ..." line).
file(GLOB must_fail_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/policies/must_fail/*.cpp")
set(must_fail_flags "-std=c++20|-I${PROJECT_SOURCE_DIR}/include")
foreach(dir IN LISTS EIGEN3_INCLUDE_DIR OpenCV_INCLUDE_DIRS CHOLMOD_INCLUDE_DIR)
  string(APPEND must_fail_flags "|-isystem|${dir}")
endforeach()
foreach(source IN LISTS must_fail_sources)
  get_filename_component(stem "${source}" NAME_WE)
  add_test(NAME policies/must_fail_${stem}
    COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER} -DSOURCE=${source}
      "-DFLAGS=${must_fail_flags}" -P "${CMAKE_CURRENT_SOURCE_DIR}/policies/expect_compile_failure.cmake")
endforeach()

# Every public header compiles on its own: one generated translation unit per header. A module's
# umbrella (subslam/<module>.hpp beside the folder subslam/<module>/) holds only includes of that
# module's headers, each checked here, and subslam/subslam.hpp includes every umbrella: its unit
# covers theirs, which were the heaviest (docs/reliability.md, "CI time").
file(GLOB_RECURSE public_headers CONFIGURE_DEPENDS RELATIVE "${PROJECT_SOURCE_DIR}/include"
     "${PROJECT_SOURCE_DIR}/include/subslam/*.hpp")
set(header_units "")
foreach(header IN LISTS public_headers)
  string(REGEX REPLACE "\\.hpp$" "" header_stem "${header}")
  if(IS_DIRECTORY "${PROJECT_SOURCE_DIR}/include/${header_stem}")
    continue()
  endif()
  string(MAKE_C_IDENTIFIER "${header}" unit)
  set(unit_file "${CMAKE_CURRENT_BINARY_DIR}/header_check/${unit}.cpp")
  file(CONFIGURE OUTPUT "${unit_file}" CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND header_units "${unit_file}")
endforeach()
add_library(subslam_header_check OBJECT ${header_units})
target_link_libraries(subslam_header_check PRIVATE subslam::subslam subslam_warnings)

# The committed single header must equal a fresh generation from include/.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME single_header/up_to_date
  COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/amalgamate.py" --check)

# Outside projects that consume subslam the three documented ways.
foreach(mode IN ITEMS find_package add_subdirectory single_header)
  add_test(NAME consumer/${mode}
    COMMAND ${CMAKE_COMMAND}
      -DMODE=${mode}
      -DSUBSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DSUBSLAM_BINARY_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_${mode}
      -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
      -P "${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake")
  set_tests_properties(consumer/${mode} PROPERTIES LABELS consumer)
endforeach()


# The Python module's tests (tests/python/), when the module is built.
if(SUBSLAM_PYTHON)
  add_subdirectory(python)
endif()
