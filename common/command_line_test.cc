#include "common/command_line.h"

#include <gtest/gtest.h>

namespace drc {
namespace {

// A program with one subcommand, `run [--count N] [FILE]`.
struct Program {
  Program() : app(MakeCommandLine("prog", "a test program")) {
    run = app->add_subcommand("run", "runs it");
    run->add_option("--count", count, "how many");
    run->add_option("FILE", file, "the input");
    app->require_subcommand(1);
  }
  std::unique_ptr<CLI::App> app;
  CLI::App* run = nullptr;
  std::string count = "1";
  std::string file;
};

TEST(CommandLine, ReadsValuesBothWaysAndTheLastOfARepeatedFlag) {
  Program program;
  StatusOr<CommandLineOutcome> outcome =
      ParseCommandLine(*program.app, {"run", "--count", "2", "x.json", "--count=3"});
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, CommandLineOutcome::kRun);
  EXPECT_EQ(program.count, "3");
  EXPECT_EQ(program.file, "x.json");
}

TEST(CommandLine, HelpOfTheSubcommandItWasGivenTo) {
  Program program;
  StatusOr<CommandLineOutcome> outcome = ParseCommandLine(*program.app, {"run", "--help"});
  ASSERT_TRUE(outcome.ok());
  EXPECT_EQ(*outcome, CommandLineOutcome::kShowHelp);
  const std::string help = program.app->help();
  EXPECT_NE(help.find("usage: prog run [OPTIONS] [FILE]"), std::string::npos) << help;
  EXPECT_NE(help.find("--count"), std::string::npos) << help;
  Program top;
  ASSERT_EQ(*ParseCommandLine(*top.app, {"-h"}), CommandLineOutcome::kShowHelp);
  EXPECT_NE(top.app->help().find("usage: prog [OPTIONS] COMMAND"), std::string::npos) << top.app->help();
}

TEST(CommandLine, FailuresNameTheFlag) {
  struct Case {
    std::vector<std::string> arguments;
    std::string field;
    std::string message;
  };
  for (const Case& c : std::vector<Case>{
           {{"run", "--count"}, "--count", "--count needs a value"},
           {{"run", "--bogus"}, "--bogus", "unknown option --bogus (see --help)"},
           {{"run", "a.json", "b.json"}, "b.json", "unexpected argument b.json"},
           {{}, "command", "A subcommand is required"},
       }) {
    Program program;
    StatusOr<CommandLineOutcome> outcome = ParseCommandLine(*program.app, c.arguments);
    ASSERT_FALSE(outcome.ok()) << c.field;
    EXPECT_EQ(outcome.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(outcome.status().field(), c.field);
    EXPECT_EQ(outcome.status().message(), c.message);
  }
}

}  // namespace
}  // namespace drc
