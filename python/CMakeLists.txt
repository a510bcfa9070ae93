# The Python module: python/subslam/ (the package) with the compiled subslam/_subslam*.so, laid
# out in ${PROJECT_BINARY_DIR}/python so that PYTHONPATH=<build>/python imports it from the
# build tree. Its target, py_subslam_module, is no dependency of anything else; the name keeps
# it out of tools/sanitize.sh's list of subslam_* targets.

set(SUBSLAM_PYTHON_PACKAGE_DIR "${PROJECT_BINARY_DIR}/python/subslam")
# The pure-Python part and the stubs, copied next to the module whenever they change.
set(SUBSLAM_PYTHON_FILES __init__.py __init__.pyi py.typed)
set(python_package_copies)
foreach(file IN LISTS SUBSLAM_PYTHON_FILES)
  add_custom_command(OUTPUT "${SUBSLAM_PYTHON_PACKAGE_DIR}/${file}"
    COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/subslam/${file}" "${SUBSLAM_PYTHON_PACKAGE_DIR}/${file}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/subslam/${file}" VERBATIM)
  list(APPEND python_package_copies "${SUBSLAM_PYTHON_PACKAGE_DIR}/${file}")
endforeach()
# NO_EXTRAS: no link-time optimization, which would make linking the System slower than compiling it.
pybind11_add_module(py_subslam_module MODULE NO_EXTRAS
  module.cpp system.cpp solver.cpp eval.cpp ${python_package_copies})
set_target_properties(py_subslam_module PROPERTIES
  OUTPUT_NAME _subslam
  LIBRARY_OUTPUT_DIRECTORY "${SUBSLAM_PYTHON_PACKAGE_DIR}"
  # pybind11 hides the module's symbols; Eigen and OpenCV inline code follows.
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(py_subslam_module PRIVATE subslam::subslam subslam_warnings)
target_compile_features(py_subslam_module PRIVATE cxx_std_20)

# Site-packages below the install prefix, as this interpreter names it: Debian's interpreter
# reads lib/python3.X/dist-packages (under /usr and /usr/local), others lib/python3.X/site-packages.
if(NOT DEFINED SUBSLAM_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c
      "import sysconfig; p = sysconfig.get_path('platlib', 'posix_prefix', vars={'base': '', 'platbase': ''}).lstrip('/'); print(p.replace('site-packages', 'dist-packages') if sysconfig.get_path('platlib').endswith('dist-packages') else p)"
    OUTPUT_VARIABLE _subslam_site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _subslam_site_result)
  if(NOT _subslam_site_result EQUAL 0 OR _subslam_site STREQUAL "")
    message(FATAL_ERROR "SUBSLAM_PYTHON: could not ask ${Python3_EXECUTABLE} for its site-packages; set SUBSLAM_PYTHON_INSTALL_DIR")
  endif()
  set(SUBSLAM_PYTHON_INSTALL_DIR "${_subslam_site}" CACHE STRING
      "Where cmake --install puts the subslam Python package, relative to the prefix")
endif()
install(TARGETS py_subslam_module LIBRARY DESTINATION "${SUBSLAM_PYTHON_INSTALL_DIR}/subslam" COMPONENT python)
list(TRANSFORM SUBSLAM_PYTHON_FILES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/subslam/")
install(FILES ${SUBSLAM_PYTHON_FILES} DESTINATION "${SUBSLAM_PYTHON_INSTALL_DIR}/subslam" COMPONENT python)
# The default vocabulary inside the package, where Vocabulary.default_path() finds it in an
# installed tree (the C++ search looks in the source tree and next to the executable).
install(FILES "${PROJECT_SOURCE_DIR}/data/vocabulary/orb_k10_l5.ssvoc"
        DESTINATION "${SUBSLAM_PYTHON_INSTALL_DIR}/subslam/data" COMPONENT python)
