# The Python module `granular` (pybind11): the compiled part _granular and the
# pure-Python package beside it, laid out in ${CMAKE_CURRENT_BINARY_DIR}/granular
# so that PYTHONPATH=<build>/python imports it from the build tree.
# NO_EXTRAS: no link-time optimisation or stripping (plain -O3 as the CLI).
pybind11_add_module(_granular MODULE NO_EXTRAS
  src/module.cpp
  src/engines.cpp
  src/stats.cpp
  src/theory.cpp
)
# The estimators and the engines (through the harness's snapshot phase); results are read by
# the pure-Python granular.load, so neither analysis nor figures is linked.
target_link_libraries(_granular PRIVATE granular::stats granular::harness granular_warnings)
set_target_properties(_granular PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/granular)

set(GRANULAR_PY_SOURCES granular/__init__.py granular/_load.py)
set(copied)
foreach(f IN LISTS GRANULAR_PY_SOURCES)
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_CURRENT_BINARY_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND copied ${CMAKE_CURRENT_BINARY_DIR}/${f})
endforeach()
add_custom_target(granular_python ALL DEPENDS ${copied} _granular)

if(GRANULAR_BUILD_TESTS)
  foreach(t test_theory test_engines test_stats test_fields test_load test_interrupt test_reliability test_replicas
            test_md_threads)
    add_test(NAME python_${t}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/${t}.py)
    set_tests_properties(python_${t} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};GRANULAR_CLI=$<TARGET_FILE:granular>;GRANULAR_SOURCE=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
