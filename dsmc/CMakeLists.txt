# The dsmc engine arrives with its own issue; until then the target exists so
# that the dependency graph (compare -> md, dsmc, theory) is in place.
add_library(granular_dsmc INTERFACE)
add_library(granular::dsmc ALIAS granular_dsmc)
target_include_directories(granular_dsmc INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
