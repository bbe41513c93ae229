// The subcommands of decant-cli, each registered on the top-level app.
#pragma once

#include <CLI/CLI.hpp>

namespace decant::cli {

void AddContainersCommand(CLI::App& app);
void AddGeometryCommand(CLI::App& app);
void AddSimCommand(CLI::App& app);
void AddDatasetCommand(CLI::App& app);
// calibrate (and calibrate intrinsics), locate, label.
void AddPerceptionCommands(CLI::App& app);
// groundtruth, estimate, evaluate.
void AddEstimationCommands(CLI::App& app);
// pour, bench pours, bench latency
void AddPourCommand(CLI::App& app);
void AddLearningCommands(CLI::App& app);

}  // namespace decant::cli
