add_library(granular_dsmc
  src/gas.cpp
  src/kicks.cpp
  src/loop_hs.cpp
  src/loop_mm.cpp
  src/params.cpp
  src/random.cpp
)
add_library(granular::dsmc ALIAS granular_dsmc)
target_include_directories(granular_dsmc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_dsmc PUBLIC granular::core)
target_link_libraries(granular_dsmc PRIVATE granular_warnings)
# The event loop is compiled with optimisation in every build type, so that the
# sanitizer (Debug) build runs the statistical physics tests in tens of seconds
# rather than minutes; ASan and UBSan still instrument all of it.
target_compile_options(granular_dsmc PRIVATE $<$<CONFIG:Debug>:-O2>)
# The DSMC benchmark (bench_dsmc) measures a2's standard error with the shared
# statistics, so it lives in compare/bench/: no dsmc target links compare.
