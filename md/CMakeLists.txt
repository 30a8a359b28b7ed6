add_library(granular_md
  src/params.cpp
  src/checkpoint.cpp
  src/invariants.cpp
  src/kick_schemes.cpp
  src/simulation.cpp
  src/sweep.cpp
)
add_library(granular::md ALIAS granular_md)
target_include_directories(granular_md PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_md PUBLIC granular::core)
target_link_libraries(granular_md PRIVATE granular_warnings)
# Threads of the re-prediction sweep (Simulation::set_threads): the
# compiler's OpenMP, private to this library.
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(granular_md PRIVATE OpenMP::OpenMP_CXX)

if(GRANULAR_BUILD_BENCHMARKS)
  add_executable(md_bench bench/md_bench.cpp)
  target_link_libraries(md_bench PRIVATE granular::md granular_warnings)
endif()
