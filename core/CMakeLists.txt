# granular_core: what more than one engine needs, written once beneath the
# three peers (md, dsmc, theory): see core/README.md and ARCHITECTURE.md.
add_library(granular_core INTERFACE)
add_library(granular::core ALIAS granular_core)
target_include_directories(granular_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
