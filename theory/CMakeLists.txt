add_library(granular_theory
  src/closed_forms.cpp
  src/enskog.cpp
  src/error.cpp
  src/sonine.cpp
)
add_library(granular::theory ALIAS granular_theory)
target_include_directories(granular_theory PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_theory PRIVATE granular_warnings)
