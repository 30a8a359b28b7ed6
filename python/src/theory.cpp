// granular.theory: the closed forms (vectorised over numpy arrays) and the
// Sonine-moment equations, with the column names of `granular theory`.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <limits>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/moment_equations.hpp"

namespace granular::python {

namespace {

/// As `granular theory`: n and chi from the volume fraction (only the time
/// and temperature scales depend on them).
theory::MomentParams moment_params(const std::string& model, int order, double e, bool nonlinear, double F,
                                   double nu) {
  theory::require_positive("nu", nu);
  const double n = theory::number_density(nu), chi = theory::chi_carnahan_starling(nu);
  theory::MomentParams p;
  p.model = theory::parse_model(model);
  p.order = order;
  p.nonlinear = nonlinear;
  p.e = e;
  p.F = F;
  p.n = n;
  p.chi = chi;
  return p;
}

std::string a_name(std::size_t k) { return "a" + std::to_string(k + 2); }

}  // namespace

void bind_theory(py::module_ m) {
  m.def(
      "a2_hs",
      [](const py::array_t<double, py::array::forcecast>& e, const py::object& d) {
        // d is a dimension: numpy's cast to int would take 2.5 as 2 silently.
        if (PyBool_Check(d.ptr()) || !PyIndex_Check(d.ptr()))
          throw py::type_error("d = " + std::string(py::repr(d)) + " is not an int (the dimension)");
        const py::int_ di = py::reinterpret_steal<py::int_>(PyNumber_Index(d.ptr()));
        if (!di) throw py::error_already_set();
        if (di < py::int_(1) || di > py::int_(std::numeric_limits<int>::max()))
          throw py::value_error("d = " + std::string(py::repr(di)) + " is outside [1, inf) (integer)");
        const int dim = di.cast<int>();
        return py::vectorize([dim](double x) { return theory::a2_hard_spheres(dim, x); })(e);
      },
      py::arg("e"), py::arg("d") = 3,
      "a2 of inelastic hard spheres, first Sonine approximation, linear (van Noije & Ernst 1998); "
      "column a2_hs of `granular theory`. Vectorised over numpy arrays.");
  m.def("a2_mm", py::vectorize([](double e) { return theory::a2_pseudo_maxwell(e); }), py::arg("e"),
        "a2 of pseudo-Maxwell molecules at small inelasticity, (1-e^2)^2/4; column a2_mm.");

  m.def(
      "steady",
      [](const std::string& model, int order, double e, bool nonlinear, double F, double nu) {
        const auto p = moment_params(model, order, e, nonlinear, F, nu);
        theory::SteadyState s;
        bool steady = true;
        {
          py::gil_scoped_release release;
          try {
            s = theory::solve_steady(p);
          } catch (const theory::NoSteadyState&) {
            steady = false;  // e = 1: the scaled state tends to the Maxwellian while T grows as 2Ft
          }
        }
        py::dict d;
        d["e"] = e;
        for (int k = 0; k + 2 <= order; ++k) d[a_name(k).c_str()] = steady ? s.a[k] : 0.0;
        d["T"] = steady ? s.T : std::numeric_limits<double>::infinity();
        d["status"] = steady ? "steady" : "none: e = 1, T grows as 2Ft";
        if (p.model == theory::Model::HardSpheres)
          d["a2_hs"] = theory::a2_hard_spheres(3, e);
        else
          d["a2_mm"] = theory::a2_pseudo_maxwell(e);
        return d;
      },
      py::arg("model") = "hs", py::arg("order") = 2, py::arg("e") = 0.5, py::arg("nonlinear") = false,
      py::arg("F") = 1.0, py::arg("nu") = 0.2145,
      "Steady state of the moment equations truncated at order K (Newton), as the row of `granular theory "
      "--model M --order K [--nonlinear] --e E`: a dict with e, a2..aK, T, a2_hs or a2_mm, status.");

  m.def(
      "evolve",
      [](const std::string& model, int order, double e, bool nonlinear, std::vector<double> times,
         std::optional<double> T0, std::vector<double> a0, const std::string& integrator, double rtol,
         double F, double nu) {
        const auto p = moment_params(model, order, e, nonlinear, F, nu);
        theory::EvolveOptions o;
        if (integrator == "cvode")
          o.integrator = theory::Integrator::Cvode;
        else if (integrator == "explicit")
          o.integrator = theory::Integrator::Explicit;
        else
          throw std::invalid_argument("integrator = '" + integrator + "' is not one of cvode, explicit");
        o.rtol = rtol;
        o.a0 = std::move(a0);
        if (T0)
          o.T0 = *T0;
        else if (e == 1.0)
          throw std::invalid_argument("evolve at e = 1 has no steady temperature to start from: give T0");
        theory::Trajectory tr;
        {
          py::gil_scoped_release release;
          if (!T0) o.T0 = theory::solve_steady(p).T;
          tr = theory::evolve(p, o, times);
        }
        const std::size_t ns = tr.states.size();
        py::array_t<double> t(ns), T(ns);
        std::vector<py::array_t<double>> a(order - 1, py::array_t<double>(ns));
        for (auto& x : a) x = py::array_t<double>(ns);
        for (std::size_t i = 0; i < ns; ++i) {
          t.mutable_at(i) = tr.states[i].t;
          T.mutable_at(i) = tr.states[i].T;
          for (std::size_t k = 0; k < a.size(); ++k) a[k].mutable_at(i) = tr.states[i].a[k];
        }
        py::dict d;
        d["e"] = e;
        d["t"] = t;
        d["T"] = T;
        for (std::size_t k = 0; k < a.size(); ++k) d[a_name(k).c_str()] = a[k];
        return d;
      },
      py::arg("model") = "hs", py::arg("order") = 2, py::arg("e") = 0.5, py::arg("nonlinear") = false,
      py::arg("times") = std::vector<double>{0.0, 1.0}, py::arg("T0") = py::none(),
      py::arg("a0") = std::vector<double>{}, py::arg("integrator") = "cvode", py::arg("rtol") = 1e-10,
      py::arg("F") = 1.0, py::arg("nu") = 0.2145,
      "T(t) and a_k(t) at the given times from a Maxwellian (or a0) at the steady T (or T0), as "
      "`granular theory --evolve`: a dict of numpy arrays t, T, a2..aK.");

  m.def(
      "collision_frequency",
      [](const std::string& model, int order, double e, double T, double nu) {
        return theory::collision_frequency(moment_params(model, order, e, false, 1.0, nu), T);
      },
      py::arg("model") = "hs", py::arg("order") = 2, py::arg("e") = 0.5, py::arg("T") = 1.0,
      py::arg("nu") = 0.2145, "Collision frequency per particle of the moment model at temperature T.");
}

}  // namespace granular::python
