// granular theory: closed-form first-Sonine a2 versus the restitution e.
#include <string>
#include <vector>

#include "commands.hpp"
#include "granular/compare/table.hpp"
#include "granular/compare/values.hpp"
#include "granular/theory/closed_forms.hpp"

namespace granular::cli {

namespace po = boost::program_options;

int run_theory(const std::vector<std::string>& args, std::ostream& out) {
  std::string e_text, format_text;
  int d = 3;
  po::options_description desc(
      "usage: granular theory [--e LIST] [--d D] [--format table|csv|json]\n\n"
      "Steady-state a2 of the white-noise heated gas in the first Sonine approximation:\n"
      "  a2_hs  inelastic hard spheres, linear in a2 (van Noije & Ernst 1998),\n"
      "         16(1-e)(1-2e^2) / (73 + 56d - 24de - 105e + 30(1-e)e^2)\n"
      "  a2_mm  pseudo-Maxwell molecules, small inelasticity: (1-e^2)^2/4 (d = 3 model)\n"
      "All quantities are dimensionless. Defaults are shown as (=value).\n\noptions");
  desc.add_options()
      ("help,h", "print this help and exit")
      ("e", po::value(&e_text)->default_value("0:1:0.1")->value_name("LIST"),
       "normal coefficient of restitution [1], each in [0, 1]: a list 0.1,0.5,0.9, "
       "a range start:stop:step (inclusive), or both mixed")
      ("d", po::value(&d)->default_value(3)->value_name("D"), "spatial dimension [1], integer >= 1 (a2_mm is the d = 3 model)")
      ("format", po::value(&format_text)->default_value("table")->value_name("FMT"), "output format: table, csv or json");
  po::variables_map vm;
  if (parse_options(args, desc, vm)) {
    out << desc << '\n';
    return 0;
  }
  const compare::Format format = compare::parse_format(format_text);
  const std::vector<double> es = compare::parse_values(e_text, "--e");

  compare::Table table("theory_closed_forms",
                       {{"e", "1", "normal coefficient of restitution"},
                        {"a2_hs", "1", "a2 of inelastic hard spheres, first Sonine approximation"},
                        {"a2_mm", "1", "a2 of pseudo-Maxwell molecules, (1-e^2)^2/4"}});
  for (double e : es)
    table.add_row({e, theory::a2_hard_spheres(d, e), theory::a2_pseudo_maxwell(e)});
  out << table.render(format);
  return 0;
}

}  // namespace granular::cli
