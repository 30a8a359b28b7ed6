# granular_stats: the estimators any engine feeds through VelocityView
# (compare/stats/README.md).
add_library(granular_stats
  src/batch_means.cpp
  src/collision_stats.cpp
  src/correlations.cpp
  src/distribution.cpp
  src/fields.cpp
  src/observables.cpp
  src/sonine_stats.cpp
  src/steady_state.cpp
  src/structure_factors.cpp
  src/tail.cpp
)
add_library(granular::stats ALIAS granular_stats)
target_include_directories(granular_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_stats
  PUBLIC granular::base granular::core
  PRIVATE granular::theory granular_warnings Eigen3::Eigen GSL::gsl)
