#include "clients/drc/figure_csv.h"

#include <cstdio>
#include <fstream>

#include <Eigen/Dense>

namespace drc::cli {

namespace fs = std::filesystem;

std::string FigureNumber(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.15g", value);
  return text;
}

bool WriteTrajectoryCsv(const fs::path& path, const std::string& index_name,
                        const std::vector<const FigureSeries*>& series) {
  std::ofstream csv(path);
  csv << index_name << ",method,epsilon,lambda,run,step,x1,x2,z1,z2\n";
  for (size_t s = 0; s < series.size(); ++s) {
    for (size_t r = 0; r < series[s]->runs.size(); ++r) {
      const ClosedLoopRun& run = series[s]->runs[r];
      for (Eigen::Index k = 0; k < run.states.rows(); ++k) {
        csv << s << "," << series[s]->method << "," << FigureNumber(series[s]->epsilon) << ","
            << FigureNumber(series[s]->lambda) << "," << r << "," << k << "," << FigureNumber(run.states(k, 0)) << ","
            << FigureNumber(run.states(k, 1)) << "," << FigureNumber(run.nominal(k, 0)) << ","
            << FigureNumber(run.nominal(k, 1)) << "\n";
      }
    }
  }
  return static_cast<bool>(csv);
}

bool WriteLinearBandsCsv(const fs::path& path, const std::vector<LinearBand>& bands) {
  std::ofstream csv(path);
  csv << "step,upper_bound,scenario_upper,kernel_upper,lower_bound,scenario_lower,kernel_lower\n";
  for (const LinearBand& band : bands) {
    csv << band.step << ",3," << FigureNumber(band.scenario_upper) << "," << FigureNumber(band.kernel_upper)
        << ",-3," << FigureNumber(band.scenario_lower) << "," << FigureNumber(band.kernel_lower) << "\n";
  }
  return static_cast<bool>(csv);
}

bool WriteExponentialBandCsv(const fs::path& path, const std::vector<ExponentialBand>& band) {
  std::ofstream csv(path);
  csv << "x1,boundary_x2,scenario_x2,kernel_x2\n";
  for (const ExponentialBand& point : band) {
    csv << FigureNumber(point.x1) << "," << FigureNumber(point.boundary_x2) << "," << FigureNumber(point.scenario_x2)
        << "," << FigureNumber(point.kernel_x2) << "\n";
  }
  return static_cast<bool>(csv);
}

bool WriteSvmGridCsv(const fs::path& path, const SvmConstraint& svm, int points) {
  std::ofstream csv(path);
  csv << "x1,x2,constraint\n";
  const Eigen::Vector2d no_error = Eigen::Vector2d::Zero();
  const StatePlane& plane = kFigurePlane;
  for (int i = 0; i < points; ++i) {
    const double x1 = plane.x1_low + (plane.x1_high - plane.x1_low) * i / (points - 1);
    if (i > 0) csv << "\n";
    for (int j = 0; j < points; ++j) {
      const double x2 = plane.x2_low + (plane.x2_high - plane.x2_low) * j / (points - 1);
      csv << FigureNumber(x1) << "," << FigureNumber(x2) << ","
          << FigureNumber(svm.Eval(Eigen::Vector2d(x1, x2), no_error)) << "\n";
    }
  }
  return static_cast<bool>(csv);
}

bool WriteSvmDatasetCsv(const fs::path& path, const SvmDataset& dataset) {
  std::ofstream csv(path);
  csv << "x1,x2,label\n";
  for (Eigen::Index i = 0; i < dataset.samples.rows(); ++i) {
    csv << FigureNumber(dataset.samples(i, 0)) << "," << FigureNumber(dataset.samples(i, 1)) << ","
        << dataset.labels[i] << "\n";
  }
  return static_cast<bool>(csv);
}

bool WriteSatisfactionGridCsv(const fs::path& path, const std::vector<GridCell>& cells) {
  std::ofstream csv(path);
  csv << "method,lambda,epsilon,lambda_index,epsilon_index,satisfaction,standard_error,mean_cost,failed_steps,runs,"
         "steps\n";
  for (const GridCell& cell : cells) {
    const FigureSeries& series = *cell.series;
    const ClosedLoopResult& result = series.result;
    csv << series.method << "," << FigureNumber(series.lambda) << "," << FigureNumber(series.epsilon) << ","
        << cell.lambda_index << "," << cell.epsilon_index << "," << FigureNumber(result.satisfaction) << ","
        << FigureNumber(result.standard_error) << "," << FigureNumber(result.mean_cost) << "," << result.failed_steps
        << "," << result.runs << "," << result.steps << "\n";
  }
  return static_cast<bool>(csv);
}

bool WriteSummaryCsv(const fs::path& path, const std::vector<std::pair<std::string, const FigureSeries*>>& rows) {
  std::ofstream csv(path);
  csv << "figure,method,epsilon,lambda,scenario_count,noise_variance,satisfaction,standard_error,mean_cost,"
         "failed_steps,runs,steps\n";
  for (const auto& [figure, series] : rows) {
    const ClosedLoopResult& result = series->result;
    csv << figure << "," << series->method << "," << FigureNumber(series->epsilon) << ","
        << FigureNumber(series->lambda) << "," << series->scenario_count << "," << FigureNumber(series->noise_variance)
        << "," << FigureNumber(result.satisfaction) << "," << FigureNumber(result.standard_error) << ","
        << FigureNumber(result.mean_cost) << "," << result.failed_steps << "," << result.runs << "," << result.steps
        << "\n";
  }
  return static_cast<bool>(csv);
}

}  // namespace drc::cli
