# granular_base: what every layer of compare/ uses (compare/base/README.md).
add_library(granular_base
  src/io.cpp
  src/table.cpp
  src/values.cpp
)
add_library(granular::base ALIAS granular_base)
target_include_directories(granular_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_base
  PUBLIC granular::core
  PRIVATE granular_warnings nlohmann_json::nlohmann_json)
