# granular_harness: scenes, tasks, the runner, the engine adaptors and the
# point files: the only place that knows all three engines
# (compare/harness/README.md).
add_library(granular_harness
  src/result_files.cpp
  src/results.cpp
  src/run_dsmc.cpp
  src/run_md.cpp
  src/run_theory.cpp
  src/runner.cpp
  src/scene.cpp
  src/scene_derived.cpp
)
add_library(granular::harness ALIAS granular_harness)
target_include_directories(granular_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_harness
  PUBLIC granular::stats granular::base granular::theory granular::dsmc granular::md
  PRIVATE granular_warnings nlohmann_json::nlohmann_json Boost::program_options)
granular_use_version_header(granular_harness)
target_compile_definitions(granular_harness PRIVATE
  GRANULAR_SOURCE_SCENES="${PROJECT_SOURCE_DIR}/data/scenes")
