# Builds and runs the consumer project in MODE. For find_package, installs subslam first into a
# prefix inside WORK_DIR. Invoked by CTest with -P.
foreach(var MODE SUBSLAM_SOURCE_DIR SUBSLAM_BINARY_DIR WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run.cmake: ${var} is not set")
  endif()
endforeach()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run_step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result)
  if(NOT result EQUAL 0)
    list(JOIN ARGN " " command)
    message(FATAL_ERROR "consumer (${MODE}) failed: ${command}")
  endif()
endfunction()

set(configure_args -S "${SUBSLAM_SOURCE_DIR}/tests/consumer" -B "${WORK_DIR}/build"
    -DMODE=${MODE} -DSUBSLAM_SOURCE_DIR=${SUBSLAM_SOURCE_DIR}
    -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE})
if(MODE STREQUAL "find_package")
  run_step(${CMAKE_COMMAND} --install "${SUBSLAM_BINARY_DIR}" --prefix "${WORK_DIR}/prefix")
  list(APPEND configure_args -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
endif()
run_step(${CMAKE_COMMAND} ${configure_args})
run_step(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run_step("${WORK_DIR}/build/consumer")
