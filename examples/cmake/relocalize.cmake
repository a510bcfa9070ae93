# subslam_relocalize on the bundled TUM cabinet subset: the paper's evaluation (map from all
# frames but every 5th, the rest relocalized), then the saved maps of subslam_run and of that run
# used again with --map, and a file that is not a map refused.
set(reloc_dir "${CMAKE_CURRENT_BINARY_DIR}/relocalize_test")
file(MAKE_DIRECTORY "${reloc_dir}")
add_test(NAME examples/relocalize_holdout
  COMMAND $<TARGET_FILE:subslam_relocalize> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --holdout-every 5 --synchronous --save-map "${reloc_dir}/holdout.map"
    --plot "${reloc_dir}/holdout.png" --output "${reloc_dir}/holdout.txt" --json)
set_tests_properties(examples/relocalize_holdout PROPERTIES
  PASS_REGULAR_EXPRESSION "\"frames_built\":47,.*\"frames_queried\":11,.*\"map_ate_rmse\""
  FIXTURES_SETUP reloc_holdout_map)
add_test(NAME examples/run_save_map
  COMMAND $<TARGET_FILE:subslam_run> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --synchronous --quiet --save-map "${reloc_dir}/run.map" --json)
set_tests_properties(examples/run_save_map PROPERTIES
  PASS_REGULAR_EXPRESSION "\"posed_percentage\":100," FIXTURES_SETUP reloc_run_map)
add_test(NAME examples/relocalize_saved_map
  COMMAND $<TARGET_FILE:subslam_relocalize> --map "${reloc_dir}/run.map"
    --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58" --quiet --json)
set_tests_properties(examples/relocalize_saved_map PROPERTIES
  PASS_REGULAR_EXPRESSION "\"mode\":\"map\",.*\"frames_queried\":58,.*\"ate_rmse_relocalized\""
  FIXTURES_REQUIRED reloc_run_map)
add_test(NAME examples/relocalize_holdout_map_again
  COMMAND $<TARGET_FILE:subslam_relocalize> --map "${reloc_dir}/holdout.map"
    --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58" --quiet --json)
set_tests_properties(examples/relocalize_holdout_map_again PROPERTIES
  PASS_REGULAR_EXPRESSION "\"mode\":\"map\"" FIXTURES_REQUIRED reloc_holdout_map)
add_test(NAME examples/relocalize_not_a_map
  COMMAND $<TARGET_FILE:subslam_relocalize> --map "${PROJECT_SOURCE_DIR}/data/vocabulary/orb_k10_l5.ssvoc"
    --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58")
set_tests_properties(examples/relocalize_not_a_map PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*not a subslam map")
add_test(NAME examples/relocalize_needs_one_mode
  COMMAND $<TARGET_FILE:subslam_relocalize> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58")
set_tests_properties(examples/relocalize_needs_one_mode PROPERTIES
  PASS_REGULAR_EXPRESSION "exactly one of --map, --split and --holdout-every")
