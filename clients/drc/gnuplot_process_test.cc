#include "clients/drc/gnuplot_process.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace drc::cli {
namespace {

namespace fs = std::filesystem;

// /bin/sh stands in for gnuplot: RunGnuplot runs `program script`.
class GnuplotProcess : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(testing::TempDir()) / ("drc_gnuplot_process_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Script(const std::string& text) {
    const fs::path path = dir_ / "script.sh";
    std::ofstream(path) << text;
    return path.string();
  }
  std::string Log() const { return (dir_ / "log").string(); }

  fs::path dir_;
};

TEST_F(GnuplotProcess, FindsProgramsOnPathAndByPath) {
  EXPECT_TRUE(FindProgram("sh"));
  EXPECT_TRUE(FindProgram("/bin/sh"));
  EXPECT_FALSE(FindProgram("drc-no-such-program"));
  EXPECT_FALSE(FindProgram("/nonexistent/sh"));
}

TEST_F(GnuplotProcess, CleanExitIsOk) {
  EXPECT_TRUE(RunGnuplot("sh", Script("echo rendered\n"), Log()).ok());
  std::ifstream log(Log());
  std::string line;
  std::getline(log, line);
  EXPECT_EQ(line, "rendered");
}

TEST_F(GnuplotProcess, AnErrorInTheLogFailsEvenAfterExitZero) {
  const Status status = RunGnuplot("sh", Script("echo 'line 3: error: undefined variable' >&2\n"), Log());
  EXPECT_EQ(status.code(), StatusCode::kInternal);
  EXPECT_NE(status.message().find("gnuplot reported: line 3: error: undefined variable"), std::string::npos);
}

TEST_F(GnuplotProcess, NonZeroExitAndMissingProgramFail) {
  const Status exited = RunGnuplot("sh", Script("exit 3\n"), Log());
  EXPECT_NE(exited.message().find("exited with status 3"), std::string::npos) << exited.ToString();
  const Status killed = RunGnuplot("sh", Script("kill -9 $$\n"), Log());
  EXPECT_NE(killed.message().find("killed by signal 9"), std::string::npos) << killed.ToString();
  const Status missing = RunGnuplot("drc-no-such-program", Script(""), Log());
  EXPECT_NE(missing.message().find("cannot run drc-no-such-program"), std::string::npos) << missing.ToString();
}

}  // namespace
}  // namespace drc::cli
