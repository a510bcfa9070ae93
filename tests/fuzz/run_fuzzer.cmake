# One short fuzzing run for CTest: a fresh working corpus (new inputs go there, never into the
# committed seeds), the seeds and past findings read as further corpora, findings written under WORK_DIR.
# Past findings (inputs that crashed a reader before its fix) are seeds too. The seed and the
# number of runs are fixed so that the suite is deterministic: the same inputs on every machine
# (a slow machine may stop earlier at the time cap, never later). Open-ended fuzzing with random
# seeds is the long run of docs/reliability.md.
set(extra_seeds)
if(IS_DIRECTORY "${FINDINGS}")
  set(extra_seeds "${FINDINGS}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/corpus" "${WORK_DIR}/artifacts")
execute_process(
  COMMAND "${FUZZER}" "${WORK_DIR}/corpus" "${SEEDS}" ${extra_seeds}
    -seed=1 -runs=10000 -max_total_time=${SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
    -artifact_prefix=${WORK_DIR}/artifacts/
  RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "${FUZZER} found a problem (exit ${result}); the input is in ${WORK_DIR}/artifacts")
endif()
