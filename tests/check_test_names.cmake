# Fails when a test's name, as ctest lists it (Catch2's test-case name after
# the "exe: " TEST_PREFIX), is longer than MAX characters: ctest pads every line
# of its log to the longest name, so one long name makes the whole log hard to
# read (issue 32, item 2). Put the detail in the test body or a comment.
#   cmake -DCTEST=ctest -DBUILD_DIR=build/release -DMAX=80 -P tests/check_test_names.cmake
foreach(var CTEST BUILD_DIR MAX)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_test_names: -D${var}=... is required")
  endif()
endforeach()
execute_process(COMMAND ${CTEST} --test-dir ${BUILD_DIR} --show-only=json-v1
                OUTPUT_VARIABLE json RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_test_names: ctest --show-only=json-v1 failed (${rc}): ${err}")
endif()
string(JSON tests GET "${json}" tests)
string(JSON n LENGTH "${tests}")
if(n EQUAL 0)
  message(FATAL_ERROR "check_test_names: ctest lists no tests in ${BUILD_DIR}")
endif()
math(EXPR last "${n} - 1")
set(longest 0)
set(too_long 0)
foreach(i RANGE ${last})
  string(JSON name GET "${tests}" ${i} name)
  string(LENGTH "${name}" len)
  if(len GREATER longest)
    set(longest ${len})
  endif()
  if(len GREATER MAX)
    math(EXPR too_long "${too_long} + 1")
    message("${len} characters: ${name}")
  endif()
  # A Catch2 name that begins with '-' reaches the test executable as an option,
  # not as the name of the test to run: its ctest test fails without running it.
  if(name MATCHES "^[^:]*:-")
    math(EXPR too_long "${too_long} + 1")
    message("begins with '-': ${name}")
  endif()
  # catch_discover_tests splits a name at ';' (a CMake list separator): the second
  # half is registered as a test of its own, beginning with a space, that runs nothing.
  if(name MATCHES "^[^:]*: ")
    math(EXPR too_long "${too_long} + 1")
    message("split at a ';' (begins with a space): ${name}")
  endif()
endforeach()
if(too_long GREATER 0)
  message(FATAL_ERROR "check_test_names: ${too_long} of ${n} test names exceed ${MAX} characters, begin with '-' or were split at a ';'")
endif()
message("check_test_names: ${n} tests, the longest name ${longest} characters (limit ${MAX})")
