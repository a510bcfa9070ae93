# Compiles SOURCE (syntax only) and passes when the compilation fails with the text of the
# file's "// expect: ..." line in the compiler's output: a policy that breaks its concept is
# refused at compile time, by name.
#   cmake -DCOMPILER=c++ -DSOURCE=file.cpp "-DFLAGS=-std=c++20|-I..." -P expect_compile_failure.cmake
file(STRINGS "${SOURCE}" expect_line REGEX "^// expect: " LIMIT_COUNT 1)
if(NOT expect_line)
  message(FATAL_ERROR "${SOURCE} has no '// expect: ...' line")
endif()
string(REGEX REPLACE "^// expect: " "" expected "${expect_line}")
string(REPLACE "|" ";" flags "${FLAGS}")
execute_process(
  COMMAND "${COMPILER}" ${flags} -fsyntax-only "${SOURCE}"
  RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(result EQUAL 0)
  message(FATAL_ERROR "${SOURCE} compiled, but it must not")
endif()
string(FIND "${out}${err}" "${expected}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${SOURCE} failed to compile, but the diagnostic does not name '${expected}':\n${err}")
endif()
message(STATUS "${SOURCE}: refused, the diagnostic names '${expected}'")
