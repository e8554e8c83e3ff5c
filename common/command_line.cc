#include "common/command_line.h"

#include <algorithm>
#include <functional>

namespace drc {
namespace {

// Lets `app` and every subcommand below it keep the words they do not
// know, so that ParseCommandLine names the first one (CLI11's own error
// lists them all without saying which is the flag).
void AllowExtras(CLI::App& app) {
  app.allow_extras();
  for (CLI::App* subcommand : app.get_subcommands([](CLI::App*) { return true; })) AllowExtras(*subcommand);
}

// CLI11's messages start with the option's name ("--runs: ..."), except
// those about the command line as a whole ("A subcommand is required").
Status StatusFromParseError(const CLI::ParseError& error) {
  const std::string message = error.what();
  if (message.rfind("-", 0) != 0) return Status::Invalid("command", message);
  const std::string flag = message.substr(0, message.find_first_of(": "));
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&error) != nullptr) {
    return Status::Invalid(flag, flag + " needs a value");
  }
  return Status::Invalid(flag, message);
}

}  // namespace

std::unique_ptr<CLI::App> MakeCommandLine(const std::string& name, const std::string& description) {
  auto app = std::make_unique<CLI::App>(description, name);
  app->get_formatter()->label("Usage", "usage");
  app->get_formatter()->label("SUBCOMMAND", "COMMAND");
  app->get_formatter()->label("SUBCOMMANDS", "COMMANDS");
  app->get_formatter()->column_width(34);
  app->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  return app;
}

StatusOr<CommandLineOutcome> ParseCommandLine(CLI::App& app, const std::vector<std::string>& arguments) {
  AllowExtras(app);
  // CLI11 takes the words last first.
  std::vector<std::string> reversed(arguments.rbegin(), arguments.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return CommandLineOutcome::kShowHelp;
  } catch (const CLI::ParseError& error) {
    return StatusFromParseError(error);
  }
  const std::vector<std::string> extras = app.remaining(true);
  if (!extras.empty()) {
    const std::string& word = extras.front();
    if (word.size() > 1 && word[0] == '-') return Status::Invalid(word, "unknown option " + word + " (see --help)");
    return Status::Invalid(word, "unexpected argument " + word);
  }
  return CommandLineOutcome::kRun;
}

}  // namespace drc
