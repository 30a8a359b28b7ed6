# The md engine arrives with its own issue; until then the target exists so
# that the dependency graph (compare -> md, dsmc, theory) is in place.
add_library(granular_md INTERFACE)
add_library(granular::md ALIAS granular_md)
target_include_directories(granular_md INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
