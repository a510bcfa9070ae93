# Every examples/<name>.cpp becomes build/bin/subslam_<name>. Each module's CTest entries for its
# examples (run on a small input) live in examples/cmake/<module>.cmake.
file(GLOB example_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# These examples use only the pose graph, its solvers and g2o files: they link subslam::core_solver
# (no OpenCV), which also keeps OpenCV out of those headers.
set(subslam_core_solver_examples optimize add_outliers)
# These use System<DefaultPolicies>: they link its one compiled instance.
set(subslam_default_system_examples run relocalize)
foreach(source IN LISTS example_sources)
  get_filename_component(stem "${source}" NAME_WE)
  add_executable(subslam_${stem} "${source}")
  if(stem IN_LIST subslam_core_solver_examples)
    target_link_libraries(subslam_${stem} PRIVATE subslam::core_solver subslam_warnings)
  else()
    target_link_libraries(subslam_${stem} PRIVATE subslam::subslam subslam_warnings)
  endif()
  if(stem IN_LIST subslam_default_system_examples)
    target_link_libraries(subslam_${stem} PRIVATE subslam_default_system)
  endif()
  target_include_directories(subslam_${stem} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  # Examples run from a build of this tree find the bundled data (vocabulary, demo sequence).
  target_compile_definitions(subslam_${stem} PRIVATE SUBSLAM_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endforeach()

if(SUBSLAM_BUILD_TESTS)
  file(GLOB example_test_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmake/*.cmake")
  foreach(file IN LISTS example_test_files)
    include("${file}")
  endforeach()
endif()
