cmake_minimum_required(VERSION 3.21)

# The version lives in one place, include/subslam/version.hpp.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/subslam/version.hpp" _subslam_version_lines
     REGEX "#define SUBSLAM_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(_line IN LISTS _subslam_version_lines)
  if(_line MATCHES "#define SUBSLAM_VERSION_(MAJOR|MINOR|PATCH) ([0-9]+)")
    set(_subslam_version_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
  endif()
endforeach()

project(subslam
  VERSION ${_subslam_version_MAJOR}.${_subslam_version_MINOR}.${_subslam_version_PATCH}
  DESCRIPTION "Header-only monocular visual SLAM on a submap pose graph"
  LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(SUBSLAM_BUILD_TESTS "Build subslam's tests" ${PROJECT_IS_TOP_LEVEL})
option(SUBSLAM_BUILD_EXAMPLES "Build subslam's examples and tools" ${PROJECT_IS_TOP_LEVEL})
option(SUBSLAM_BUILD_BENCHMARKS "Build subslam's benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(SUBSLAM_WARNINGS_AS_ERRORS "Treat warnings in subslam's own targets as errors" OFF)
# Four test sources per translation unit halve a normal build's CPU time; under ASan the
# instrumented unity units compile superlinearly slower (docs/reliability.md), so
# tools/sanitize.sh turns this off.
option(SUBSLAM_UNITY_TESTS "Compile the module test binaries as unity builds" ON)
# The module test binaries (tests/<module>/); off, SUBSLAM_BUILD_TESTS keeps the rest of the
# suite: header self-containment, compile-failure, consumer and example entries. tools/test.sh
# turns it off in its normal build when the sanitizer step runs the unit tests anyway.
option(SUBSLAM_UNIT_TESTS "Build and register the module unit test binaries" ON)
option(SUBSLAM_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(SubslamDependencies)

add_library(subslam INTERFACE)
add_library(subslam::subslam ALIAS subslam)
target_compile_features(subslam INTERFACE cxx_std_20)
target_include_directories(subslam INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(subslam INTERFACE ${SUBSLAM_DEPENDENCY_TARGETS})

# The pose graph, its solvers and g2o files (graph/, solver/, io/g2o.hpp) include no OpenCV: tools
# built on them alone link this target instead, and a stray OpenCV include there fails to compile.
add_library(subslam_core_solver INTERFACE)
add_library(subslam::core_solver ALIAS subslam_core_solver)
target_compile_features(subslam_core_solver INTERFACE cxx_std_20)
target_include_directories(subslam_core_solver INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(subslam_core_solver INTERFACE ${SUBSLAM_CORE_SOLVER_DEPENDENCY_TARGETS})

if(PROJECT_IS_TOP_LEVEL)
  # Executables under their subslam_ names in build/bin, so the README and docs can name them.
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

# Warning flags for our own targets only (never on the interface target users link).
add_library(subslam_warnings INTERFACE)
target_compile_options(subslam_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${SUBSLAM_WARNINGS_AS_ERRORS}>:-Werror>)

# System<DefaultPolicies> compiled once for our own binaries that use it: linking this object
# library adds the instance and declares it extern in the consumer (system/system.hpp's end).
add_library(subslam_default_system OBJECT EXCLUDE_FROM_ALL cmake/default_system.cpp)
target_link_libraries(subslam_default_system PUBLIC subslam::subslam PRIVATE subslam_warnings)
target_compile_definitions(subslam_default_system INTERFACE SUBSLAM_EXTERN_DEFAULT_SYSTEM)

# The Python module (python/, docs/python.md): a separate target that no C++ user links. On by
# default in a top-level build when pybind11, the Python headers and an interpreter that imports
# numpy are found (Python3_EXECUTABLE picks the interpreter); off by default under
# add_subdirectory, whose parent builds all targets; -DSUBSLAM_PYTHON=ON makes a missing piece an error.
set(_subslam_python_default OFF)
if((NOT DEFINED SUBSLAM_PYTHON AND PROJECT_IS_TOP_LEVEL) OR SUBSLAM_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  set(_subslam_python_missing "")
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
    if(NOT pybind11_FOUND)
      set(_subslam_python_missing "pybind11 (Debian: pybind11-dev)")
    endif()
    execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy"
                    RESULT_VARIABLE _subslam_numpy OUTPUT_QUIET ERROR_QUIET)
    if(NOT _subslam_numpy EQUAL 0)
      list(APPEND _subslam_python_missing "numpy for ${Python3_EXECUTABLE} (Debian: python3-numpy)")
    endif()
  else()
    set(_subslam_python_missing "Python 3 with its headers (Debian: python3-dev)")
  endif()
  if(_subslam_python_missing)
    if(SUBSLAM_PYTHON)
      message(FATAL_ERROR "SUBSLAM_PYTHON is ON but missing: ${_subslam_python_missing}")
    endif()
    message(STATUS "subslam: Python module off, missing: ${_subslam_python_missing}")
  else()
    set(_subslam_python_default ON)
  endif()
endif()
option(SUBSLAM_PYTHON "Build the subslam Python module (python/)" ${_subslam_python_default})
if(SUBSLAM_PYTHON)
  message(STATUS "subslam: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")
  add_subdirectory(python)
endif()

set(SUBSLAM_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared datasets (tests and benchmarks skip what needs it when it is absent)")

if(SUBSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SUBSLAM_BUILD_TESTS OR SUBSLAM_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(SUBSLAM_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt")
  add_subdirectory(examples)
endif()
if(SUBSLAM_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()

# Installation: headers, the exported interface target, and a relocatable package config.
set(SUBSLAM_CONFIG_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/cmake/subslam")
install(DIRECTORY include/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(TARGETS subslam subslam_core_solver EXPORT subslamTargets)
install(EXPORT subslamTargets NAMESPACE subslam:: DESTINATION "${SUBSLAM_CONFIG_INSTALL_DIR}")
configure_package_config_file(cmake/subslamConfig.cmake.in
  "${PROJECT_BINARY_DIR}/subslamConfig.cmake"
  INSTALL_DESTINATION "${SUBSLAM_CONFIG_INSTALL_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/subslamConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES
  "${PROJECT_BINARY_DIR}/subslamConfig.cmake"
  "${PROJECT_BINARY_DIR}/subslamConfigVersion.cmake"
  cmake/FindCHOLMOD.cmake
  DESTINATION "${SUBSLAM_CONFIG_INSTALL_DIR}")
