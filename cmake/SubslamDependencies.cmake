# Finds subslam's dependencies and lists their targets in SUBSLAM_DEPENDENCY_TARGETS.
# The installed subslamConfig.cmake finds the same packages again with find_dependency.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d video videoio)
find_package(CHOLMOD REQUIRED)
find_package(Threads REQUIRED)

set(SUBSLAM_DEPENDENCY_TARGETS
  Eigen3::Eigen
  opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d opencv_video opencv_videoio
  CHOLMOD::CHOLMOD
  Threads::Threads)
# What graph/, solver/ and io/g2o.hpp need (the subslam::core_solver target): no OpenCV.
set(SUBSLAM_CORE_SOLVER_DEPENDENCY_TARGETS Eigen3::Eigen CHOLMOD::CHOLMOD Threads::Threads)
