# subslam_evaluate on the bundled demo ground truth (against itself: ATE ~ 0, every pose
# associated), with a plot, and on bad input.
set(_eval_gt "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58/groundtruth.txt")
set(_eval_out "${CMAKE_CURRENT_BINARY_DIR}/eval_test")
file(MAKE_DIRECTORY "${_eval_out}")

add_test(NAME examples/evaluate_self
  COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_gt}" --est "${_eval_gt}"
          --align sim3 --plot "${_eval_out}/self.png")
set_tests_properties(examples/evaluate_self PROPERTIES
  PASS_REGULAR_EXPRESSION "\"ate_rmse\":(0|[0-9.]+e-(0[7-9]|[1-9][0-9])),.*\"count\":58,.*\"scale\":(1|0\\.99999|1\\.00000)"
  FIXTURES_SETUP eval_plot)
add_test(NAME examples/evaluate_plot_written
  COMMAND ${CMAKE_COMMAND} -E sha256sum "${_eval_out}/self.png")
set_tests_properties(examples/evaluate_plot_written PROPERTIES FIXTURES_REQUIRED eval_plot)

add_test(NAME examples/evaluate_no_alignment
  COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_gt}" --est "${_eval_gt}" --align none
          --max-dt 0)
set_tests_properties(examples/evaluate_no_alignment PROPERTIES
  PASS_REGULAR_EXPRESSION "^\\{\"ate_rmse\":0,\"ate_mean\":0,\"ate_median\":0,\"ate_max\":0,\"count\":58,")

add_test(NAME examples/evaluate_missing_file
  COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_gt}" --est "${_eval_out}/absent.txt")
set_tests_properties(examples/evaluate_missing_file PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*absent.txt: cannot open")
add_test(NAME examples/evaluate_bad_align
  COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_gt}" --est "${_eval_gt}" --align sim(3))
set_tests_properties(examples/evaluate_bad_align PROPERTIES WILL_FAIL TRUE)

if(EXISTS "${SUBSLAM_SHARED_DATA_DIR}/sequences/kitti_07_first160/poses/07.txt")
  set(_eval_kitti "${SUBSLAM_SHARED_DATA_DIR}/sequences/kitti_07_first160/poses/07.txt")
  add_test(NAME examples/evaluate_kitti_format
    COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_kitti}" --est "${_eval_kitti}" --align se3)
  set_tests_properties(examples/evaluate_kitti_format PROPERTIES
    PASS_REGULAR_EXPRESSION "\"count\":160,")
endif()

add_test(NAME examples/evaluate_dataset
  COMMAND $<TARGET_FILE:subslam_evaluate> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
          --est "${_eval_gt}" --align se3)
set_tests_properties(examples/evaluate_dataset PROPERTIES PASS_REGULAR_EXPRESSION "\"count\":58,")
