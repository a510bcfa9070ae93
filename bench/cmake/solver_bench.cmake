# Ceres is the solver benchmark's peer, optional: the bench compares against it when the Debian
# package libceres-dev is installed and skips those rows otherwise. Never a library dependency.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  target_link_libraries(subslam_solver_bench PRIVATE Ceres::ceres)
  target_compile_definitions(subslam_solver_bench PRIVATE SUBSLAM_BENCH_HAVE_CERES=1)
  message(STATUS "subslam_solver_bench: comparing against Ceres ${Ceres_VERSION}")
else()
  message(STATUS "subslam_solver_bench: Ceres not found, its rows are skipped")
endif()
