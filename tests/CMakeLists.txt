# One test binary per module (tests/<module>/*.cpp), one CTest entry per source file, so that a
# failure names its file while the build stays lean.
find_path(DOCTEST_INCLUDE_DIR NAMES doctest/doctest.h REQUIRED)

add_library(subslam_doctest_main OBJECT support/doctest_main.cpp)
target_include_directories(subslam_doctest_main SYSTEM PUBLIC "${DOCTEST_INCLUDE_DIR}")
target_compile_features(subslam_doctest_main PUBLIC cxx_std_20)

set(SUBSLAM_TEST_MODULES core graph solver io features place sim eval system)
foreach(module IN LISTS SUBSLAM_TEST_MODULES)
  file(GLOB module_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp")
  if(NOT module_sources)
    continue()
  endif()
  set(target subslam_tests_${module})
  add_executable(${target} ${module_sources} $<TARGET_OBJECTS:subslam_doctest_main>)
  target_link_libraries(${target} PRIVATE subslam::subslam subslam_warnings)
  target_include_directories(${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_include_directories(${target} SYSTEM PRIVATE "${DOCTEST_INCLUDE_DIR}")
  target_compile_definitions(${target} PRIVATE
    SUBSLAM_SHARED_DATA_DIR="${SUBSLAM_SHARED_DATA_DIR}"
    SUBSLAM_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    SUBSLAM_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  foreach(source IN LISTS module_sources)
    get_filename_component(stem "${source}" NAME_WE)
    get_filename_component(name "${source}" NAME)
    add_test(NAME ${module}/${stem} COMMAND ${target} "--source-file=*${module}/${name}")
  endforeach()
endforeach()

# Every public header compiles on its own: one generated translation unit per header.
file(GLOB_RECURSE public_headers CONFIGURE_DEPENDS RELATIVE "${PROJECT_SOURCE_DIR}/include"
     "${PROJECT_SOURCE_DIR}/include/subslam/*.hpp")
set(header_units "")
foreach(header IN LISTS public_headers)
  string(MAKE_C_IDENTIFIER "${header}" unit)
  set(unit_file "${CMAKE_CURRENT_BINARY_DIR}/header_check/${unit}.cpp")
  file(CONFIGURE OUTPUT "${unit_file}" CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND header_units "${unit_file}")
endforeach()
add_library(subslam_header_check OBJECT ${header_units})
target_link_libraries(subslam_header_check PRIVATE subslam::subslam subslam_warnings)

# The committed single header must equal a fresh generation from include/.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME single_header/up_to_date
  COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/amalgamate.py" --check)

# Outside projects that consume subslam the three documented ways.
foreach(mode IN ITEMS find_package add_subdirectory single_header)
  add_test(NAME consumer/${mode}
    COMMAND ${CMAKE_COMMAND}
      -DMODE=${mode}
      -DSUBSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DSUBSLAM_BINARY_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_${mode}
      -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
      -P "${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake")
  set_tests_properties(consumer/${mode} PROPERTIES LABELS consumer)
endforeach()
