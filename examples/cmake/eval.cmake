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
# Against itself the figures beside the ATE say "faithful": nothing left to the collapse
# baseline, the extent kept, no orientation error.
add_test(NAME examples/evaluate_self_figures
  COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_gt}" --est "${_eval_gt}")
set_tests_properties(examples/evaluate_self_figures PROPERTIES
  PASS_REGULAR_EXPRESSION "\"ate_collapse_ratio\":(0|[0-9.]+e-(0[7-9]|[1-9][0-9])),\"extent_ratio\":(1|0\\.99999|1\\.00000)[0-9]*,\"rotation_rmse_deg\":(0|[0-9.]+e-(0[5-9]|[1-9][0-9])),")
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

# Against a perturbed copy: the ground truth scaled by 0.5, turned 30° about z, shifted, with
# ±1 cm alternating along z before the transform. Sim(3) alignment must undo the transform and
# leave an ATE near 1 cm.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  set(_eval_perturb [=[
import math, sys
c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
out = open(sys.argv[2], 'w')
for i, line in enumerate(l for l in open(sys.argv[1]) if l.strip() and not l.startswith('#')):
    t, x, y, z = (float(v) for v in line.split()[:4])
    z += 0.01 if i % 2 == 0 else -0.01
    out.write(f'{t} {0.5 * (c * x - s * y) + 3} {0.5 * (s * x + c * y) - 1} {0.5 * z + 2} 0 0 0 1\n')
]=])
  add_test(NAME examples/evaluate_perturbed_setup
    COMMAND Python3::Interpreter -c "${_eval_perturb}" "${_eval_gt}" "${_eval_out}/perturbed.txt")
  set_tests_properties(examples/evaluate_perturbed_setup PROPERTIES FIXTURES_SETUP eval_perturbed)
  add_test(NAME examples/evaluate_perturbed
    COMMAND $<TARGET_FILE:subslam_evaluate> --gt "${_eval_gt}" --est "${_eval_out}/perturbed.txt")
  set_tests_properties(examples/evaluate_perturbed PROPERTIES
    FIXTURES_REQUIRED eval_perturbed
    PASS_REGULAR_EXPRESSION "\"ate_rmse\":0\\.0(09[5-9]|10[0-4])[0-9]*,.*\"count\":58,.*\"scale\":(1\\.99|2\\.00)")
endif()
