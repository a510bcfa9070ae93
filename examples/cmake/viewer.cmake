# The viewer page of a short run, loaded in a real browser: subslam_run writes the page and its
# JSON line (the setup), tests/browser/viewer_selftest.sh opens the page in headless Chromium
# (skipped without one) and leaves a screenshot in the build folder.
set(_viewer_out "${CMAKE_CURRENT_BINARY_DIR}/viewer_test")
file(MAKE_DIRECTORY "${_viewer_out}")
add_test(NAME examples/viewer_cabinet_run
  COMMAND sh -c "\"$1\" --dataset tum \"$2\" --synchronous --quiet --json --viewer \"$3/cabinet.html\" > \"$3/run.json\""
          sh $<TARGET_FILE:subslam_run> "${PROJECT_SOURCE_DIR}/data/tum_fr3_cabinet_sub58" "${_viewer_out}")
set_tests_properties(examples/viewer_cabinet_run PROPERTIES FIXTURES_SETUP viewer_page TIMEOUT 300)
add_test(NAME examples/viewer_cabinet_browser
  COMMAND sh "${PROJECT_SOURCE_DIR}/tests/browser/viewer_selftest.sh" "${_viewer_out}/cabinet.html"
          "${_viewer_out}/run.json" "${_viewer_out}/cabinet.png")
set_tests_properties(examples/viewer_cabinet_browser PROPERTIES
  FIXTURES_REQUIRED viewer_page SKIP_RETURN_CODE 77 TIMEOUT 240 LABELS browser)
