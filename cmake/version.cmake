# Writes OUT (a header defining GRANULAR_GIT_DESCRIBE) from `git describe`,
# at build time, and only when the text changes, so that every run.json names
# the commit its binary was built from.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE describe
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT describe)
  set(describe "${FALLBACK}")
endif()
set(text "#pragma once\n#define GRANULAR_GIT_DESCRIBE \"${describe}\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
