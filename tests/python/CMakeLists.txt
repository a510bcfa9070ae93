# The Python tests (pytest), one CTest entry per test file, with the module of this build on
# PYTHONPATH. py_reference_run is their C++ counterpart (and bench/python_overhead.py's); like
# the module it is named outside tools/sanitize.sh's subslam_* target list.
add_executable(py_reference_run reference_run.cpp)
target_link_libraries(py_reference_run PRIVATE subslam::subslam subslam_warnings subslam_default_system)
target_compile_definitions(py_reference_run PRIVATE SUBSLAM_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

set(python_test_environment
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
  "SUBSLAM_PY_REFERENCE_RUN=$<TARGET_FILE:py_reference_run>"
  "SUBSLAM_SHARED_DATA_DIR=${SUBSLAM_SHARED_DATA_DIR}"
  "SUBSLAM_REPO_DATA_DIR=${PROJECT_SOURCE_DIR}/data"
  # test_install.py installs the python component of this build into a temporary prefix.
  "SUBSLAM_BINARY_DIR=${PROJECT_BINARY_DIR}"
  "SUBSLAM_CMAKE=${CMAKE_COMMAND}"
  "SUBSLAM_PYTHON_INSTALL_DIR=${SUBSLAM_PYTHON_INSTALL_DIR}")
# The χ² comparison runs the command-line solver, and the example test subslam_run, when the
# examples are built (else they skip).
if(SUBSLAM_BUILD_EXAMPLES)
  list(APPEND python_test_environment "SUBSLAM_OPTIMIZE=${PROJECT_BINARY_DIR}/bin/subslam_optimize"
       "SUBSLAM_RUN=${PROJECT_BINARY_DIR}/bin/subslam_run")
endif()

file(GLOB python_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
foreach(test_file IN LISTS python_tests)
  get_filename_component(stem "${test_file}" NAME_WE)
  add_test(NAME python/${stem}
    COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${test_file}")
  set_tests_properties(python/${stem} PROPERTIES
    LABELS python
    ENVIRONMENT "${python_test_environment}")
endforeach()
