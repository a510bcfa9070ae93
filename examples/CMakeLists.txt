# Every examples/<name>.cpp becomes build/bin/subslam_<name>. Each module's CTest entries for its
# examples (run on a small input) live in examples/cmake/<module>.cmake.
file(GLOB example_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
foreach(source IN LISTS example_sources)
  get_filename_component(stem "${source}" NAME_WE)
  add_executable(subslam_${stem} "${source}")
  target_link_libraries(subslam_${stem} PRIVATE subslam::subslam subslam_warnings)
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
