# granular_figures: gnuplot figures of a result directory, drawn from its CSV
# tables alone (compare/figures/README.md).
add_library(granular_figures
  src/figures.cpp
  src/figure_specs_chaos.cpp
  src/figure_specs_correlations.cpp
  src/figure_specs_sonine.cpp
)
add_library(granular::figures ALIAS granular_figures)
target_include_directories(granular_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_figures
  PUBLIC granular::base
  PRIVATE granular_warnings)
# The gnuplot style every figure loads (src/figure_style.gp), compiled in:
# granular writes it beside the figure scripts of each result directory.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/figure_style.gp)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/src/figure_style.gp GRANULAR_FIGURE_STYLE)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/figure_style.hpp
  CONTENT "#pragma once\n// Generated from compare/figures/src/figure_style.gp by compare/figures/CMakeLists.txt.\nnamespace granular::compare {\ninline constexpr const char* figure_style = R\"granular_gp(@GRANULAR_FIGURE_STYLE@)granular_gp\";\n}\n"
  @ONLY)
target_include_directories(granular_figures PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
