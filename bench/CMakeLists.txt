# Every bench/<name>.cpp becomes build/bin/subslam_<name>. Benchmarks print JSON lines and are
# not part of the test suite; per-benchmark extras (optional peers) live in bench/cmake/*.cmake.
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# These benchmarks use only the pose graph, its solvers and g2o files: they link subslam::core_solver
# (no OpenCV), which also keeps OpenCV out of those headers.
set(subslam_core_solver_benchmarks solver_bench generate_graph)
foreach(source IN LISTS bench_sources)
  get_filename_component(stem "${source}" NAME_WE)
  add_executable(subslam_${stem} "${source}")
  if(stem IN_LIST subslam_core_solver_benchmarks)
    target_link_libraries(subslam_${stem} PRIVATE subslam::core_solver subslam_warnings)
  else()
    target_link_libraries(subslam_${stem} PRIVATE subslam::subslam subslam_warnings)
  endif()
  if(stem STREQUAL "solver_bench")
    # The process settings of subslam_optimize (examples/common/solver_process.hpp).
    target_include_directories(subslam_${stem} PRIVATE "${PROJECT_SOURCE_DIR}/examples")
  endif()
  if(stem STREQUAL "system_bench")
    target_link_libraries(subslam_${stem} PRIVATE subslam_default_system)  # System<DefaultPolicies>
  endif()
  target_include_directories(subslam_${stem} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(subslam_${stem} PRIVATE
    SUBSLAM_SHARED_DATA_DIR="${SUBSLAM_SHARED_DATA_DIR}"
    SUBSLAM_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endforeach()

file(GLOB bench_extra_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmake/*.cmake")
foreach(file IN LISTS bench_extra_files)
  include("${file}")
endforeach()
