cmake_minimum_required(VERSION 3.25)
project(granular VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "DSMC-versus-MD workbench for the white-noise heated granular gas")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANULAR_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(GRANULAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRANULAR_BUILD_TESTS "Build the Catch2 test suite" ON)
option(GRANULAR_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(GRANULAR_FUZZ "Build the libFuzzer targets (clang; everything instrumented)" OFF)
# On by default where pybind11 and numpy are installed; off in sanitizer and
# fuzzing builds, whose instrumented code a stock Python cannot load.
if(GRANULAR_SANITIZE OR GRANULAR_FUZZ)
  set(granular_python_default OFF)
else()
  set(granular_python_default ON)
endif()
option(GRANULAR_PYTHON "Build the Python module granular (pybind11-dev, python3-numpy)" ${granular_python_default})

# Warning and sanitizer flags live on one interface target that every project
# target links privately, so they never leak to consumers.
add_library(granular_warnings INTERFACE)
# Off, because GCC 12 reports them falsely on standard-library code:
#  -Wmissing-field-initializers: members left out of C++20 designated
#    initialisers, which take their default member initialisers;
#  -Wrestrict, -Wmaybe-uninitialized: std::string and std::variant inlined at
#    -O3 (GCC bugs 105329 and 107138).
target_compile_options(granular_warnings INTERFACE -Wall -Wextra -Wpedantic
  -Wno-missing-field-initializers
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict -Wno-maybe-uninitialized>
  $<$<BOOL:${GRANULAR_WERROR}>:-Werror>)
if(GRANULAR_SANITIZE)
  target_compile_options(granular_warnings INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(granular_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(GRANULAR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GRANULAR_FUZZ needs clang (cmake --preset fuzz)")
  endif()
  target_compile_options(granular_warnings INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(granular_warnings INTERFACE -fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------------------
# Dependencies: all from Debian packages. A missing one stops configure with
# the name of the package that provides it.
# ---------------------------------------------------------------------------
set(GRANULAR_APT_PACKAGES "cmake g++ ninja-build libeigen3-dev libgsl-dev libsundials-dev libboost-program-options-dev catch2 nlohmann-json3-dev gnuplot-nox pybind11-dev python3-dev python3-numpy python3-pandas python3-pytest python3-matplotlib python3-setuptools python3-wheel python3-venv python3-pip")

macro(granular_require_package pkg debian_pkg)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR
      "granular: dependency '${pkg}' not found. It comes from the Debian package "
      "'${debian_pkg}':\n    sudo apt-get install -y ${debian_pkg}\n"
      "(scripts/setup installs every dependency: ${GRANULAR_APT_PACKAGES})")
  endif()
endmacro()

granular_require_package(Eigen3 libeigen3-dev NO_MODULE)
granular_require_package(GSL libgsl-dev)
granular_require_package(SUNDIALS libsundials-dev NO_MODULE COMPONENTS cvode arkode kinsol nvecserial sunmatrixdense sunlinsoldense)
granular_require_package(Boost libboost-program-options-dev COMPONENTS program_options)
granular_require_package(nlohmann_json nlohmann-json3-dev NO_MODULE)
if(GRANULAR_BUILD_TESTS)
  granular_require_package(Catch2 catch2 NO_MODULE)
endif()

# The Python module. Debian's interpreter is preferred over others on PATH,
# because scripts/setup installs numpy, pandas and pytest for it; pass
# -DPython3_EXECUTABLE=... to build for another. The libraries are then
# compiled as position-independent code (they are linked into the module);
# -fno-semantic-interposition keeps GCC inlining across functions as it does
# for the executables.
if(GRANULAR_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    target_compile_options(granular_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)
    message(STATUS "granular: Python module for ${Python3_EXECUTABLE} (numpy ${Python3_NumPy_VERSION}, pybind11 ${pybind11_VERSION})")
  else()
    message(STATUS "granular: Python module not built (needs pybind11-dev, python3-dev, python3-numpy; scripts/setup installs them)")
    set(GRANULAR_PYTHON OFF)
  endif()
endif()

add_subdirectory(core)
add_subdirectory(theory)
add_subdirectory(dsmc)
add_subdirectory(md)
add_subdirectory(compare)

if(GRANULAR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANULAR_PYTHON)
  add_subdirectory(python)  # after enable_testing(): it registers the pytest suite
endif()
if(GRANULAR_FUZZ)
  add_subdirectory(fuzz)
endif()
