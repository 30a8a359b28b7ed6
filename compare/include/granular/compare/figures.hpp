#pragma once
// Figures of a result directory, drawn by gnuplot from the CSV tables beside
// them: each figure has its script DIR/figures/NAME.gp, which reads only the
// CSV files of DIR, so every figure can be redrawn (or restyled) from the data.
#include <string>
#include <vector>

namespace granular::compare {

/// Writes the scripts for every figure the tables in `dir` support and runs
/// gnuplot on them, producing NAME.svg and NAME.png in dir/figures. Returns
/// the figure names. Throws std::runtime_error if gnuplot is missing or fails
/// (the message names the script).
std::vector<std::string> render_figures(const std::string& dir);

}  // namespace granular::compare
