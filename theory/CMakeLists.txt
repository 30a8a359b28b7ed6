add_library(granular_theory
  src/closed_forms.cpp
  src/collisional_moments.cpp
  src/discrete_forcing.cpp
  src/enskog.cpp
  src/error.cpp
  src/integrators.cpp
  src/moment_equations.cpp
  src/quadrature.cpp
  src/sonine.cpp
)
add_library(granular::theory ALIAS granular_theory)
target_include_directories(granular_theory PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(granular_theory PUBLIC granular::core)
# GSL (Gauss rules), Eigen (Newton) and SUNDIALS (CVODE, ARKODE) are private:
# none of their types appears in a public header.
target_link_libraries(granular_theory PRIVATE granular_warnings GSL::gsl Eigen3::Eigen
  SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)

if(GRANULAR_BUILD_BENCHMARKS)
  add_executable(bench_theory bench/bench_theory.cpp)
  target_link_libraries(bench_theory PRIVATE granular::theory granular_warnings)
endif()
