#include "clients/drc/figure_plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "clients/drc/figure_csv.h"
#include "clients/drc/figure_tightening.h"

namespace drc::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kScenarioColor = "#e08000";  // orange, as in the paper
constexpr const char* kRobustColor = "#000000";    // black: the regularized method
constexpr const char* kThirdColor = "#1b9e77";     // green: Kernel DRC in (b)
constexpr const char* kBrownBand = "fc rgb '#a0522d' fs transparent solid 0.35 noborder";
constexpr const char* kBlueBand = "fc rgb '#3b6fd6' fs transparent solid 0.35 noborder";
constexpr const char* kTerminal = "set terminal pngcairo size 900,760 font 'sans,10' noenhanced\n";

// The script names files by absolute path so it works from any cwd.
std::string Quoted(const fs::path& path) { return GnuplotQuote(fs::absolute(path).string()); }

std::string Percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f%%", 100 * fraction);
  return text;
}

std::string PlaneRanges() {
  const StatePlane& plane = kFigurePlane;
  std::ostringstream ranges;
  ranges << "set xrange [" << plane.x1_low << ":" << plane.x1_high << "]\nset yrange [" << plane.x2_low << ":"
         << plane.x2_high << "]\n";
  return ranges.str();
}

// (a) x2 over time with the bands of C_lin.
std::string LinearFigurePlot(const FiguresOptions& options, const FigureFiles& files, const FigurePlotData& data) {
  const std::string csv = Quoted(files.linear_csv), bands = Quoted(files.linear_tightening);
  const int plotted = data.plotted_runs;
  std::ostringstream gp;
  gp << kTerminal << "set output " << Quoted(files.linear_png) << "\n"
     << "set title " << GnuplotQuote("Figure 2(a): linear constraint |x2| <= 3, lambda = " +
                                     FigureNumber(options.trajectory_lambda) + ", " + std::to_string(options.runs) +
                                     " runs (" + std::to_string(plotted) + " drawn)") << "\n"
     << "set xlabel 'time step k'\nset ylabel 'x2'\nset grid\nset key below\n"
     << "set xrange [0:" << options.steps << "]\nset yrange [-5:4]\n"
     << "plot " << bands << " skip 1 using 1:5:6 with filledcurves " << kBrownBand
     << " title 'scenario tightening', \\\n  " << bands << " skip 1 using 1:6:7 with filledcurves " << kBlueBand
     << " title 'additional Kernel DRC tightening', \\\n  " << bands << " skip 1 using 1:2:3 with filledcurves "
     << kBrownBand << " notitle, \\\n  " << bands << " skip 1 using 1:3:4 with filledcurves " << kBlueBand
     << " notitle, \\\n  3 with lines lw 2 lc rgb 'red' title 'constraint x2 = +-3', -3 with lines lw 2 lc rgb 'red' "
        "notitle"
     << TrajectoryPlots(csv, 0, plotted, kScenarioColor, SeriesTitle(*data.linear[0]), "$6", "$8", "$6", "$10")
     << TrajectoryPlots(csv, 1, plotted, kRobustColor, SeriesTitle(*data.linear[1]), "$6", "$8", "$6", "$10")
     << "\n";
  return gp.str();
}

// (b) the state plane over the SVM's zero contour.
std::string SvmFigurePlot(const FiguresOptions& options, const FigureFiles& files, const FigurePlotData& data) {
  const std::string csv = Quoted(files.svm_csv), grid = Quoted(files.svm_grid), dataset = Quoted(files.svm_dataset);
  std::ostringstream gp;
  gp << "reset\nset datafile separator ','\n"
     << "set view map\nunset surface\nset contour base\n"
     // Contour tables come out whitespace-separated whatever `set table
     // ... separator` says; re-tabulating them `with table` applies it, so
     // the comma-separated plot below can read them.
     << "set cntrparam levels discrete 0\nset table $boundary_raw\nsplot " << grid << " skip 1 using 1:2:3 with lines\n"
     << "unset table\nset cntrparam levels discrete " << FigureNumber(-data.rkhs_margin)
     << "\nset table $margin_raw\nsplot " << grid << " skip 1 using 1:2:3 with lines\nunset table\n"
     << "set datafile separator whitespace\n"
     // Column 3 keeps each point's contour segment (column(-1), the data
     // block), which `with table` would otherwise lose: the plot breaks
     // the line where it changes instead of joining separate branches.
     << "set table $boundary separator comma\nplot $boundary_raw using 1:2:(column(-1)) with table\nunset table\n"
     << "set table $margin separator comma\nplot $margin_raw using 1:2:(column(-1)) with table\nunset table\n"
     << "reset\nset datafile separator ','\n"
     << kTerminal << "set output " << Quoted(files.svm_png) << "\nlast = -1\n"
     << "set title " << GnuplotQuote("Figure 2(b): learned SVM constraint (libsvm, " +
                                     std::to_string(data.svm_support_vectors) + " SVs, ||C||_H = " +
                                     FigureNumber(std::round(data.svm_rkhs_norm * 100) / 100) + "), lambda = " +
                                     FigureNumber(options.trajectory_lambda)) << "\n"
     << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key below\n"
     << PlaneRanges()
     << "plot " << dataset << " skip 1 using 1:($3 > 0 ? $2 : NaN) with points pt 7 ps 0.25 "
        "lc rgb '#9ecae1' title 'training data, safe', \\\n  "
     << dataset << " skip 1 using 1:($3 < 0 ? $2 : NaN) with points pt 7 ps 0.25 "
        "lc rgb '#fcbba1' title 'training data, unsafe', \\\n  "
     << "-2.5 + 0.75 * sin(0.5 * x) with lines dt 3 lw 1 lc rgb 'gray40' title 'true boundary of the data', \\\n  "
     << "$boundary using 1:(segment = $3, y = (segment == last ? $2 : NaN), last = segment, y) with lines lw 2 "
        "lc rgb 'red' title 'SVM boundary C = 0', \\\n  "
     << "$margin using 1:(segment = $3, y = (segment == last ? $2 : NaN), last = segment, y) with lines lw 1.5 dt 4 "
        "lc rgb 'blue' title "
     << GnuplotQuote("C = -eps ||C||_H (rkhs_norm margin, eps = " + FigureNumber(options.svm_epsilon) + ")");
  const char* colors[] = {kScenarioColor, kRobustColor, kThirdColor};
  for (size_t s = 0; s < data.svm.size() && s < 3; ++s) {
    gp << TrajectoryPlots(csv, s, data.plotted_runs, colors[s], SeriesTitle(*data.svm[s]), "$7", "$8", "$9", "$10");
  }
  gp << "\n";
  return gp.str();
}

// (c) the state plane with the C_exp bands at time T.
std::string SmallSampleFigurePlot(const FiguresOptions& options, const FigureFiles& files,
                                  const FigurePlotData& data) {
  const std::string csv = Quoted(files.small_csv), bands = Quoted(files.small_tightening);
  std::ostringstream gp;
  gp << "reset\nset datafile separator ','\n" << kTerminal << "set output " << Quoted(files.small_png) << "\n"
     << "set title " << GnuplotQuote("Figure 2(c): no shift, N = " + std::to_string(options.small_sample_count) +
                                     " scenarios, noise " + FigureNumber(options.small_sample_noise_variance) +
                                     " I, Kernel DRC eps = " + FigureNumber(std::round(data.small_radius * 1000) / 1000) +
                                     " (Lemma 1, alpha = " + FigureNumber(options.small_sample_alpha) + ")") << "\n"
     << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key below\n"
     << PlaneRanges()
     << "plot " << bands << " skip 1 using 1:2:3 with filledcurves " << kBrownBand
     << " title 'scenario tightening at t = T', \\\n  " << bands << " skip 1 using 1:3:4 with filledcurves "
     << kBlueBand << " title 'additional Kernel DRC tightening', \\\n  "
     << "-5 + exp(0.1 * x) with lines lw 2 lc rgb 'red' title 'C_exp boundary x2 = -5 + exp(0.1 x1)'"
     << TrajectoryPlots(csv, 0, data.plotted_runs, kScenarioColor, SeriesTitle(*data.small[0]), "$7", "$8", "$9", "$10")
     << TrajectoryPlots(csv, 1, data.plotted_runs, kRobustColor, SeriesTitle(*data.small[1]), "$7", "$8", "$9", "$10")
     << "\n";
  return gp.str();
}

// (d) one panel per series of trajectories.csv.
std::string KernelFigurePlot(const FiguresOptions& options, const FigureFiles& files, const FigurePlotData& data) {
  const std::string csv = Quoted(files.trajectories);
  const size_t panels = data.kernel_panels.size();
  const int columns = panels > 1 ? 2 : 1;
  const int rows = static_cast<int>((panels + columns - 1) / columns);
  const int plotted = data.plotted_runs;
  std::ostringstream gp;
  gp << "reset\nset datafile separator ','\n"
     << "set terminal pngcairo size " << 560 * columns << "," << 420 * rows << " font 'sans,10' noenhanced\n"
     << "set output " << Quoted(files.kernel_png) << "\n"
     << "boundary(x) = -5 + exp(0.1 * x)\n"
     << "set multiplot layout " << rows << "," << columns << " title 'Figure 2(d): closed-loop trajectories, lambda = "
     << FigureNumber(options.trajectory_lambda) << " (solid: realized x, dashed: nominal z; red: C_exp boundary)'\n"
     << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key top right\n"
     << "set xrange [-4:12]\nset yrange [-6:3]\n";
  for (size_t p = 0; p < panels; ++p) {
    const FigureSeries& series = *data.kernel_panels[p];
    const std::string name =
        series.method == "kernel" ? "Kernel DRC, eps = " + FigureNumber(series.epsilon) : series.method + " method";
    gp << "set title " << GnuplotQuote(name + " (satisfied " + Percent(series.result.satisfaction) + ")") << "\n"
       << "plot boundary(x) with lines lw 2 lc rgb 'red' title 'x2 = -5 + exp(0.1 x1)'";
    if (plotted > 0) {
      gp << ", \\\n  for [r=0:" << plotted - 1 << "] " << csv << " skip 1 using (($1 == " << p
         << " && $5 == r) ? $7 : NaN):8 with linespoints pt 7 ps 0.5 lw 1.5 lc r+1 title sprintf('run %d', r)"
         << ", \\\n  for [r=0:" << plotted - 1 << "] " << csv << " skip 1 using (($1 == " << p
         << " && $5 == r) ? $9 : NaN):10 with lines dt 2 lc r+1 notitle";
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  return gp.str();
}

// The appendix grid: one heat map per method.
std::string SatisfactionGridPlot(const FiguresOptions& options, const FigureFiles& files, const FigurePlotData& data) {
  const std::string csv = Quoted(files.grid);
  std::ostringstream gp;
  gp << "reset\nset datafile separator ','\n"
     << "set terminal pngcairo size 1120,460 font 'sans,10' noenhanced\n"
     << "set output " << Quoted(files.grid_png) << "\n"
     << "set multiplot layout 1,2 title 'Closed-loop satisfaction rate of C_exp, " << options.runs << " runs x "
     << options.steps << " steps'\n"
     << "set xlabel 'model mismatch lambda'\nset ylabel 'radius eps'\n"
     << "set xtics " << GnuplotTics(options.grid_lambdas) << "\nset ytics " << GnuplotTics(options.grid_epsilons)
     << "\n"
     << "set xrange [-0.5:" << options.grid_lambdas.size() - 0.5 << "]\n"
     << "set yrange [-0.5:" << options.grid_epsilons.size() - 0.5 << "]\n"
     << "set cbrange [" << FigureNumber(std::min(data.lowest_satisfaction, 1.0 - 1e-3))
     << ":1]\nset palette defined (0 '#b2182b', 1 '#fddbc7', 2 '#2166ac')\n"
     << "set style fill solid 1.0 noborder\nunset key\n";
  for (const std::string& method : data.grid_methods) {
    const std::string name = method == "kernel" ? "Kernel DRC" : "gradient regularization";
    gp << "set title " << GnuplotQuote(name) << "\n"
       << "plot " << csv << " skip 1 using (strcol(1) eq '" << method
       << "' ? $4 : NaN):5:(0.5):(0.5):6 with boxxyerror fc palette, \\\n  " << csv << " skip 1 using (strcol(1) eq '"
       << method << "' ? $4 : NaN):5:(sprintf('%.3f', $6)) with labels font 'sans,12'\n";
  }
  gp << "unset multiplot\n";
  return gp.str();
}

}  // namespace

std::string GnuplotQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    quoted += c;
    if (c == '\'') quoted += '\'';
  }
  return quoted + "'";
}

std::string GnuplotTics(const std::vector<double>& values) {
  std::string tics = "(";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) tics += ", ";
    tics += '"';
    tics += FigureNumber(values[i]);
    tics += "\" ";
    tics += std::to_string(i);
  }
  return tics + ")";
}

std::string SeriesTitle(const FigureSeries& series) {
  std::string name = series.method == "kernel" ? "Kernel DRC" : series.method;
  if (series.method != "scenario") {
    char epsilon[32];
    std::snprintf(epsilon, sizeof epsilon, "%.3g", series.epsilon);
    name += std::string(", eps = ") + epsilon;
  }
  return name + " (satisfied " + Percent(series.result.satisfaction) + ")";
}

std::string TrajectoryPlots(const std::string& csv, size_t index, int plotted, const std::string& color,
                            const std::string& title, const std::string& x_realized, const std::string& y_realized,
                            const std::string& x_nominal, const std::string& y_nominal) {
  if (plotted <= 0) return "";
  const std::string select = "($1 == " + std::to_string(index) + " && $5 == r) ? ";
  std::string plots;
  plots += ", \\\n  for [r=0:" + std::to_string(plotted - 1) + "] " + csv + " skip 1 using (" + select + x_realized +
           " : NaN):(" + y_realized + ") with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '" + color +
           "' title (r == 0 ? " + GnuplotQuote(title + ", realized") + " : '')";
  plots += ", \\\n  for [r=0:" + std::to_string(plotted - 1) + "] " + csv + " skip 1 using (" + select + x_nominal +
           " : NaN):(" + y_nominal + ") with lines dt 2 lw 1.5 lc rgb '" + color + "' title (r == 0 ? " +
           GnuplotQuote(title + ", nominal") + " : '')";
  return plots;
}

std::string FiguresScript(const FiguresOptions& options, const FigureFiles& files, const FigurePlotData& data) {
  return std::string("set datafile separator ','\n") + LinearFigurePlot(options, files, data) +
         SvmFigurePlot(options, files, data) + SmallSampleFigurePlot(options, files, data) +
         KernelFigurePlot(options, files, data) + SatisfactionGridPlot(options, files, data);
}

}  // namespace drc::cli
