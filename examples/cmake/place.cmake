# subslam_train_vocabulary on a small input: one folder of the training images, a small tree.
if(EXISTS "${SUBSLAM_SHARED_DATA_DIR}/vocabulary_training/visp_mire2")
  add_test(NAME examples/train_vocabulary
    COMMAND $<TARGET_FILE:subslam_train_vocabulary>
      --out "${CMAKE_CURRENT_BINARY_DIR}/train_vocabulary_test.ssvoc"
      --branching 6 --depth 3 --features 300
      "${SUBSLAM_SHARED_DATA_DIR}/vocabulary_training/visp_mire2")
  set_tests_properties(examples/train_vocabulary PROPERTIES
    PASS_REGULAR_EXPRESSION "wrote .*k = 6, L = 3")
endif()
# A missing input is an error with a message, not a crash.
add_test(NAME examples/train_vocabulary_missing_input
  COMMAND $<TARGET_FILE:subslam_train_vocabulary>
    --out "${CMAKE_CURRENT_BINARY_DIR}/never_written.ssvoc" "${PROJECT_SOURCE_DIR}/no/such/folder")
set_tests_properties(examples/train_vocabulary_missing_input PROPERTIES
  PASS_REGULAR_EXPRESSION "no such file or folder")
