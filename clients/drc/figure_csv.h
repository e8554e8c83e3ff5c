#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "clients/drc/figure_series.h"
#include "clients/drc/figure_tightening.h"
#include "solvers/constraints/svm_constraint.h"
#include "solvers/learning/svm_training.h"

namespace drc::cli {

/// The CSV files of `drc experiment figures`, the data the gnuplot script
/// draws. Every writer returns false when the file cannot be written (the
/// caller names the path); numbers are written with 15 significant digits.

/// `value` with 15 significant digits ("%.15g"), as every CSV cell and
/// every number in the gnuplot script.
std::string FigureNumber(double value);

/// One row per (series, run, step): `index_name`,method,epsilon,lambda,run,
/// step,x1,x2,z1,z2, where the first column is the series' position in
/// `series` ("panel" in trajectories.csv, "series" elsewhere).
bool WriteTrajectoryCsv(const std::filesystem::path& path, const std::string& index_name,
                        const std::vector<const FigureSeries*>& series);

/// figure2a_tightening.csv: step, the bounds +3 / -3 and their tightenings.
bool WriteLinearBandsCsv(const std::filesystem::path& path, const std::vector<LinearBand>& bands);

/// figure2c_tightening.csv: x1, boundary_x2, scenario_x2, kernel_x2.
bool WriteExponentialBandCsv(const std::filesystem::path& path, const std::vector<ExponentialBand>& band);

/// figure2b_svm_grid.csv: C(x, 0) of `svm` on `points` x `points` values
/// across kFigurePlane, in gnuplot's grid layout (blocks of constant x1
/// separated by an empty line) for its contourer.
bool WriteSvmGridCsv(const std::filesystem::path& path, const SvmConstraint& svm, int points);

/// figure2b_svm_dataset.csv: x1, x2, label (+1 safe, -1 unsafe).
bool WriteSvmDatasetCsv(const std::filesystem::path& path, const SvmDataset& dataset);

/// A cell of the appendix grid: `series` at grid position (lambda_index,
/// epsilon_index).
struct GridCell {
  const FigureSeries* series = nullptr;
  size_t lambda_index = 0;
  size_t epsilon_index = 0;
};

/// satisfaction_grid.csv: one row per cell, in the given order.
bool WriteSatisfactionGridCsv(const std::filesystem::path& path, const std::vector<GridCell>& cells);

/// figure2_summary.csv: one row per (figure name, series).
bool WriteSummaryCsv(const std::filesystem::path& path,
                     const std::vector<std::pair<std::string, const FigureSeries*>>& rows);

}  // namespace drc::cli
