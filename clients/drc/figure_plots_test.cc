#include "clients/drc/figure_plots.h"

#include <string>

#include <gtest/gtest.h>

namespace drc::cli {
namespace {

TEST(FigurePlots, QuotesDoubleTheQuoteAndNothingElse) {
  EXPECT_EQ(GnuplotQuote("plain"), "'plain'");
  EXPECT_EQ(GnuplotQuote("it's"), "'it''s'");
  EXPECT_EQ(GnuplotQuote("a\\b\"c"), "'a\\b\"c'");
}

TEST(FigurePlots, TicsPlaceEachValueAtItsIndex) {
  EXPECT_EQ(GnuplotTics({0, 0.05, 0.1}), "(\"0\" 0, \"0.05\" 1, \"0.1\" 2)");
  EXPECT_EQ(GnuplotTics({}), "()");
}

TEST(FigurePlots, SeriesTitleNamesMethodRadiusAndRate) {
  FigureSeries kernel;
  kernel.method = "kernel";
  kernel.epsilon = 0.1;
  kernel.result.satisfaction = 0.9125;
  EXPECT_EQ(SeriesTitle(kernel), "Kernel DRC, eps = 0.1 (satisfied 91.2%)");
  FigureSeries scenario;
  scenario.method = "scenario";
  scenario.result.satisfaction = 1;
  EXPECT_EQ(SeriesTitle(scenario), "scenario (satisfied 100.0%)");
}

TEST(FigurePlots, TrajectoryPlotsDrawRealizedSolidAndNominalDashed) {
  EXPECT_EQ(TrajectoryPlots("'f.csv'", 1, 0, "#000000", "t", "$7", "$8", "$9", "$10"), "");
  const std::string plots = TrajectoryPlots("'f.csv'", 1, 2, "#000000", "it's", "$7", "$8", "$9", "$10");
  EXPECT_EQ(plots,
            ", \\\n  for [r=0:1] 'f.csv' skip 1 using (($1 == 1 && $5 == r) ? $7 : NaN):($8) with linespoints pt 7 "
            "ps 0.4 lw 1.5 lc rgb '#000000' title (r == 0 ? 'it''s, realized' : '')"
            ", \\\n  for [r=0:1] 'f.csv' skip 1 using (($1 == 1 && $5 == r) ? $9 : NaN):($10) with lines dt 2 lw "
            "1.5 lc rgb '#000000' title (r == 0 ? 'it''s, nominal' : '')");
}

}  // namespace
}  // namespace drc::cli
