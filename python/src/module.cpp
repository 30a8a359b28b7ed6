// The Python module granular._granular: the engines, the theory and the shared
// statistics of compare/, for exploration from numpy (python/README.md).
// Submodules are defined in their own files; this one only assembles them.
#include <pybind11/pybind11.h>

#include "bindings.hpp"

PYBIND11_MODULE(_granular, m) {
  m.doc() =
      "granular: DSMC-versus-MD workbench for the white-noise heated granular gas (compiled core). "
      "Use the package `granular`, which re-exports these submodules.";
  granular::python::bind_theory(m.def_submodule("theory", "closed forms and Sonine-moment equations"));
  granular::python::bind_dsmc(m.def_submodule("dsmc", "DSMC of the Enskog-Boltzmann equation"));
  granular::python::bind_md(m.def_submodule("md", "event-driven molecular dynamics"));
  granular::python::bind_stats(m.def_submodule("stats", "statistics shared by MD and DSMC"));
}
