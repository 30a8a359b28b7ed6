add_library(granular_compare
  src/batch_means.cpp
  src/distribution.cpp
  src/sonine_stats.cpp
  src/table.cpp
  src/values.cpp
)
add_library(granular::compare ALIAS granular_compare)
target_include_directories(granular_compare PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_compare
  PUBLIC granular::theory granular::dsmc granular::md
  PRIVATE granular_warnings nlohmann_json::nlohmann_json)

# The command-line front end. Each subcommand lives in its own file and is
# listed once in cli/commands.cpp.
add_executable(granular
  cli/main.cpp
  cli/commands.cpp
  cli/cmd_theory.cpp
  cli/cmd_md.cpp
)
target_include_directories(granular PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(granular PRIVATE granular::compare granular_warnings Boost::program_options)
target_compile_definitions(granular PRIVATE GRANULAR_VERSION="${PROJECT_VERSION}")
