// decant-cli: Decant's headless face. Each subcommand takes --json (see cli_support.h).
#include <CLI/CLI.hpp>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/unsigned_options.h"
#include "decant/base/allocator.h"

int main(int argc, char** argv) {
  decant::TuneAllocator();
  CLI::App app{"decant-cli: pour a chosen amount of liquid from what a robot's cameras see"};
  app.set_version_flag("--version", std::string("decant-cli ") + DECANT_VERSION);
  app.require_subcommand(1);
  decant::cli::AddContainersCommand(app);
  decant::cli::AddGeometryCommand(app);
  decant::cli::AddSimCommand(app);
  decant::cli::AddDatasetCommand(app);
  decant::cli::AddPerceptionCommands(app);
  decant::cli::AddEstimationCommands(app);
  decant::cli::AddPourCommand(app);
  decant::cli::AddLearningCommands(app);
  decant::cli::CheckUnsignedOptions(app);
  return decant::cli::Run(app, argc, argv);
}
