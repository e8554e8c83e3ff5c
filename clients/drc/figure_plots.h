#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "clients/drc/figure_series.h"
#include "clients/drc/figures_command.h"

namespace drc::cli {

/// The gnuplot script of `drc experiment figures`: text only, the CSVs it
/// reads are written by figure_csv.h and the script is run by
/// gnuplot_process.h.

/// `text` as a gnuplot single-quoted string. Those have no escapes but ''
/// for a quote, so a quoted path cannot break out of the string; newlines
/// must be refused before (a quoted string cannot hold one).
std::string GnuplotQuote(const std::string& text);

/// A gnuplot tic list placing `values[i]` (as its label) at position i.
std::string GnuplotTics(const std::vector<double>& values);

/// The legend entry of a series: its method, radius and satisfaction rate.
std::string SeriesTitle(const FigureSeries& series);

/// gnuplot plot clauses (each starting ", \\\n") drawing `plotted` runs of
/// series `index` of `csv` (a quoted path of a WriteTrajectoryCsv file)
/// in `color`: (x_realized, y_realized) solid with points, (x_nominal,
/// y_nominal) dashed; the columns are gnuplot expressions such as "$7".
/// Empty when `plotted` <= 0.
std::string TrajectoryPlots(const std::string& csv, size_t index, int plotted, const std::string& color,
                            const std::string& title, const std::string& x_realized, const std::string& y_realized,
                            const std::string& x_nominal, const std::string& y_nominal);

/// Every file the script reads and writes (absolute or relative to the
/// working directory; the script names them absolute).
struct FigureFiles {
  std::filesystem::path linear_csv, linear_tightening, linear_png;
  std::filesystem::path svm_csv, svm_grid, svm_dataset, svm_png;
  std::filesystem::path small_csv, small_tightening, small_png;
  std::filesystem::path trajectories, kernel_png;
  std::filesystem::path grid, grid_png;
};

/// What the script draws besides the CSVs: the series of each figure in
/// CSV order, and the numbers its titles state.
struct FigurePlotData {
  int plotted_runs = 0;  ///< runs drawn per series, <= options.runs
  std::vector<const FigureSeries*> linear, svm, small, kernel_panels;
  long svm_support_vectors = 0;
  double svm_rkhs_norm = 0;
  double rkhs_margin = 0;      ///< svm_epsilon * ||C||_H: the rkhs_norm contour is C = -margin
  double small_radius = 0;     ///< the Lemma 1 radius of (c)
  double lowest_satisfaction = 1;  ///< over the appendix grid, the colour scale's floor
  std::vector<std::string> grid_methods;  ///< RobustMethodName of each grid panel
};

/// The whole script: (a), (b), (c), (d) and the appendix grid, one PNG each.
std::string FiguresScript(const FiguresOptions& options, const FigureFiles& files, const FigurePlotData& data);

}  // namespace drc::cli
