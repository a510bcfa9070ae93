# subslam_custom_policies on the bundled TUM cabinet subset with user-side policies swapped in:
# every frame gets a pose, and the JSON line shows the swapped policy was the one used.
add_test(NAME examples/custom_policies_global
  COMMAND $<TARGET_FILE:subslam_custom_policies> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --variant global --synchronous --quiet --json)
set_tests_properties(examples/custom_policies_global PROPERTIES
  PASS_REGULAR_EXPRESSION "\"posed_percentage\":100,.*\"variant\":\"global\",\"descriptors\":\"32-byte binary\",\"place\":\"global\",\"place_queries\":[1-9]")
add_test(NAME examples/custom_policies_lm
  COMMAND $<TARGET_FILE:subslam_custom_policies> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --variant lm --synchronous --quiet --json)
set_tests_properties(examples/custom_policies_lm PROPERTIES
  PASS_REGULAR_EXPRESSION "\"posed_percentage\":100,.*\"solver\":\"lm_eigen_ldlt\",\"lm_solves\":[1-9]")
# SIFT needs a vocabulary for its descriptors: without one it is a clear error, not the default.
add_test(NAME examples/custom_policies_sift_needs_vocabulary
  COMMAND $<TARGET_FILE:subslam_custom_policies> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --variant sift)
set_tests_properties(examples/custom_policies_sift_needs_vocabulary PROPERTIES
  PASS_REGULAR_EXPRESSION "error: the sift variant needs a vocabulary for 128-float descriptors")
# The ORB vocabulary given to the SIFT variant is refused by name.
add_test(NAME examples/custom_policies_sift_wrong_vocabulary
  COMMAND $<TARGET_FILE:subslam_custom_policies> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --variant sift --vocabulary "${PROJECT_SOURCE_DIR}/data/vocabulary/orb_k10_l5.ssvoc")
set_tests_properties(examples/custom_policies_sift_wrong_vocabulary PROPERTIES
  PASS_REGULAR_EXPRESSION "the detector makes 128-float descriptors but the vocabulary is for 32-byte binary")
# With the shared training images: BRISK with a vocabulary trained for it at start-up.
if(EXISTS "${SUBSLAM_SHARED_DATA_DIR}/vocabulary_training")
  add_test(NAME examples/custom_policies_brisk_trained
    COMMAND $<TARGET_FILE:subslam_custom_policies> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
      --variant brisk --training-images "${SUBSLAM_SHARED_DATA_DIR}/vocabulary_training" --training-every 4
      --synchronous --quiet --json)
  set_tests_properties(examples/custom_policies_brisk_trained PROPERTIES
    PASS_REGULAR_EXPRESSION "\"posed_percentage\":100,.*\"variant\":\"brisk\",\"descriptors\":\"64-byte binary\",\"place\":\"bow\",\"vocabulary\":\"trained on 56 images")
endif()
