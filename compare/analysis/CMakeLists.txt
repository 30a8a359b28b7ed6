# granular_analysis: what is computed over finished results: the result
# tables and files, the decomposition of MD - theory, the finite-size fits
# (compare/analysis/README.md).
add_library(granular_analysis
  src/decomposition.cpp
  src/fields_tables.cpp
  src/finite_size.cpp
  src/outputs.cpp
  src/result_tables.cpp
  src/structure_factor_tables.cpp
)
add_library(granular::analysis ALIAS granular_analysis)
target_include_directories(granular_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_analysis
  PUBLIC granular::harness granular::stats granular::base
  PRIVATE granular::theory granular_warnings nlohmann_json::nlohmann_json)
granular_use_version_header(granular_analysis)
