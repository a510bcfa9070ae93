# subslam_run on the bundled TUM cabinet subset: every frame gets a pose, files are written.
add_test(NAME examples/run_bundled_sequence
  COMMAND $<TARGET_FILE:subslam_run> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --synchronous --output "${CMAKE_CURRENT_BINARY_DIR}/run_test_trajectory.txt"
    --output-keyframes "${CMAKE_CURRENT_BINARY_DIR}/run_test_keyframes.txt"
    --plot "${CMAKE_CURRENT_BINARY_DIR}/run_test_plot.png" --json)
set_tests_properties(examples/run_bundled_sequence PROPERTIES
  PASS_REGULAR_EXPRESSION "\"posed_percentage\":100,")
# The demo of tools/demo.sh does what the README promises: every frame tracked in one submap,
# and a trajectory well below the collapse baseline (ATE under half of it).
add_test(NAME examples/run_demo_sequence
  COMMAND $<TARGET_FILE:subslam_run> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr1_rpy_180_330"
    --synchronous --quiet --json)
set_tests_properties(examples/run_demo_sequence PROPERTIES
  PASS_REGULAR_EXPRESSION "\"submaps\":1,\"merged_fraction\":1,\"tracking_percentage\":100,.*\"ate_collapse_ratio\":0\\.[0-4]")
# With ground truth the final line carries the figures it takes to read the ATE.
add_test(NAME examples/run_report_fields
  COMMAND $<TARGET_FILE:subslam_run> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --synchronous --quiet --json)
set_tests_properties(examples/run_report_fields PROPERTIES
  PASS_REGULAR_EXPRESSION "\"ate_rmse\":[^,]+,\"ate_count\":[0-9]+,\"ate_scale\":[^,]+,\"ate_collapse_rmse\":[^,]+,\"ate_collapse_ratio\":[^,]+,\"extent_ratio\":[^,]+,\"rotation_rmse_deg\":")
# A missing dataset or an unknown option is a clear error, not a crash.
add_test(NAME examples/run_missing_dataset
  COMMAND $<TARGET_FILE:subslam_run> --dataset kitti "${PROJECT_SOURCE_DIR}/no/such/sequence")
set_tests_properties(examples/run_missing_dataset PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*not found")
add_test(NAME examples/run_unknown_option
  COMMAND $<TARGET_FILE:subslam_run> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58" --frobnicate)
set_tests_properties(examples/run_unknown_option PROPERTIES
  PASS_REGULAR_EXPRESSION "unknown option --frobnicate")
# subslam_flow_odometry on the first 20 bundled cabinet frames: one long segment, files written.
add_test(NAME examples/flow_odometry_bundled_sequence
  COMMAND $<TARGET_FILE:subslam_flow_odometry> --dataset tum "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58"
    --max-frames 20 --output "${CMAKE_CURRENT_BINARY_DIR}/flow_odometry_trajectory.txt"
    --plot "${CMAKE_CURRENT_BINARY_DIR}/flow_odometry_plot.png" --json)
set_tests_properties(examples/flow_odometry_bundled_sequence PROPERTIES
  PASS_REGULAR_EXPRESSION "\"longest_segment_frames\":(1[5-9]|20),")
add_test(NAME examples/flow_odometry_missing_dataset
  COMMAND $<TARGET_FILE:subslam_flow_odometry> --dataset tum "${PROJECT_SOURCE_DIR}/no/such/sequence")
set_tests_properties(examples/flow_odometry_missing_dataset PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*not found")
# subslam_run on a video: room.avi, 30 rendered frames written as MJPG by io/video_source_test
# (fixture room_video) with its camera and ground truth; frames come as the stream gives them.
# Without the unit tests (SUBSLAM_UNIT_TESTS off) there is no such video: the entries go with them.
if(SUBSLAM_UNIT_TESTS)
  set(room_video_dir "${PROJECT_BINARY_DIR}/tests/tmp/video_source_test/video")
  add_test(NAME examples/run_video
    COMMAND $<TARGET_FILE:subslam_run> --dataset video "${room_video_dir}/room.avi"
      --config "${room_video_dir}/room_camera.yaml" --gt "${room_video_dir}/room_groundtruth.txt"
      --output "${CMAKE_CURRENT_BINARY_DIR}/run_video_trajectory.txt" --synchronous --quiet --json)
  set_tests_properties(examples/run_video PROPERTIES FIXTURES_REQUIRED room_video
    PASS_REGULAR_EXPRESSION "\"dataset\":\"room\",\"frames\":30,.*\"ate_rmse\":")
  add_test(NAME examples/run_video_max_frames
    COMMAND $<TARGET_FILE:subslam_run> --dataset video "${room_video_dir}/room.avi"
      --config "${room_video_dir}/room_camera.yaml" --max-frames 12 --synchronous --quiet --json)
  set_tests_properties(examples/run_video_max_frames PROPERTIES FIXTURES_REQUIRED room_video
    PASS_REGULAR_EXPRESSION "\"frames\":12,")
endif()
# A video has no calibration of its own; a missing file or one that is not a video is a clear error.
add_test(NAME examples/run_video_without_config
  COMMAND $<TARGET_FILE:subslam_run> --dataset video "${PROJECT_SOURCE_DIR}/no/such/video.avi")
set_tests_properties(examples/run_video_without_config PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*video.avi: a video has no calibration: pass --config")
add_test(NAME examples/run_video_missing_file
  COMMAND $<TARGET_FILE:subslam_run> --dataset video "${PROJECT_SOURCE_DIR}/no/such/video.avi"
    --config "${PROJECT_SOURCE_DIR}/examples/config/tum_fr3.yaml")
set_tests_properties(examples/run_video_missing_file PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*video.avi: video file not found")
add_test(NAME examples/run_video_not_a_video
  COMMAND $<TARGET_FILE:subslam_run> --dataset video "${PROJECT_SOURCE_DIR}/README.md"
    --config "${PROJECT_SOURCE_DIR}/examples/config/tum_fr3.yaml")
set_tests_properties(examples/run_video_not_a_video PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*README.md: not a video OpenCV can decode")
