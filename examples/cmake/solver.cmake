# subslam_optimize and subslam_add_outliers on the bundled synthetic pose graph.
set(_solver_demo "${PROJECT_SOURCE_DIR}/data/posegraph/synthetic_sphere400.g2o")
set(_solver_out "${CMAKE_CURRENT_BINARY_DIR}/solver_examples")
file(MAKE_DIRECTORY "${_solver_out}")

add_test(NAME examples/optimize_gn
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_demo}" -o "${_solver_out}/gn.g2o" --json)
set_tests_properties(examples/optimize_gn PROPERTIES
  PASS_REGULAR_EXPRESSION "\"chi2_final\": 2252\\.7[0-9]*, \"iterations\": [0-9]+, \"converged\": true")

add_test(NAME examples/optimize_chordal_lm_ldlt
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_demo}" -o "${_solver_out}/lm.g2o"
          --init chordal --solver lm --linear ldlt --error log)
set_tests_properties(examples/optimize_chordal_lm_ldlt PROPERTIES
  PASS_REGULAR_EXPRESSION "\"converged\": true")

add_test(NAME examples/optimize_missing_file
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_out}/absent.g2o" -o "${_solver_out}/x.g2o")
set_tests_properties(examples/optimize_missing_file PROPERTIES WILL_FAIL TRUE)

add_test(NAME examples/add_outliers
  COMMAND $<TARGET_FILE:subslam_add_outliers> "${_solver_demo}" -o "${_solver_out}/outliers.g2o"
          --count 20 --seed 3 --switchable)
set_tests_properties(examples/add_outliers PROPERTIES
  FIXTURES_SETUP solver_outliers PASS_REGULAR_EXPRESSION "\"added\": 20")

add_test(NAME examples/optimize_switchable
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_out}/outliers.g2o" -o "${_solver_out}/robust.g2o"
          --robust switchable --switch-prior chi2)
set_tests_properties(examples/optimize_switchable PROPERTIES
  FIXTURES_REQUIRED solver_outliers PASS_REGULAR_EXPRESSION "\"switches_off\": 2[0-9],")

# The default rule (LoopRobustness::staged) on the file's own switches, with Vertigo's prior 1:
# exactly the 20 wrong loops off.
add_test(NAME examples/optimize_staged_default
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_out}/outliers.g2o" -o "${_solver_out}/staged.g2o")
set_tests_properties(examples/optimize_staged_default PROPERTIES
  FIXTURES_REQUIRED solver_outliers
  PASS_REGULAR_EXPRESSION "\"switches_off\": 20,.*\"robust\": \"staged\".*\"converged\": true")

add_test(NAME examples/optimize_switchable_polish
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_out}/outliers.g2o" -o "${_solver_out}/polished.g2o"
          --switch-prior chi2 --steps all --decouple 0.01 --polish)
set_tests_properties(examples/optimize_switchable_polish PROPERTIES
  FIXTURES_REQUIRED solver_outliers
  PASS_REGULAR_EXPRESSION "\"switches_off\": 2[0-9],.*\"converged\": true.*\"polish_iterations\": [1-9]")

# A bad Φ is refused with a message that names it, not a crash. CTest ignores the exit code when
# a pass expression is set: the usage line after the message is what only usage() (exit 2) prints.
foreach(_case IN ITEMS "negative|-1" "text|abc")
  string(REPLACE "|" ";" _case "${_case}")
  list(GET _case 0 _name)
  list(GET _case 1 _phi)
  add_test(NAME examples/optimize_dcs_phi_${_name}
    COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_demo}" -o "${_solver_out}/bad_phi.g2o"
            --robust dcs --dcs-phi ${_phi})
  set_tests_properties(examples/optimize_dcs_phi_${_name} PROPERTIES
    PASS_REGULAR_EXPRESSION "subslam_optimize: bad value '${_phi}' for --dcs-phi\nusage: subslam_optimize ")
endforeach()
# An infinite Φ parses as a number and is refused by SolveOptions::validate().
add_test(NAME examples/optimize_dcs_phi_infinite
  COMMAND $<TARGET_FILE:subslam_optimize> "${_solver_demo}" -o "${_solver_out}/bad_phi.g2o"
          --robust dcs --dcs-phi inf)
set_tests_properties(examples/optimize_dcs_phi_infinite PROPERTIES
  PASS_REGULAR_EXPRESSION "subslam_optimize: SolveOptions: dcs_phi must be positive and finite")
