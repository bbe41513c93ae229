// The subcommands of decant-cli, each registered on the top-level app.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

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

// `evaluate --detectors`: the paper's precision-recall curves (Figure 5b) of each detector (a
// shipped model's name or a model directory) and of the thermal labels, over `sequences`,
// against the labels and (simulated) the true masks; writes pr.png and pr.json into `out`.
nlohmann::json EvaluateDetectors(const std::vector<std::filesystem::path>& sequences,
                                 const std::vector<std::string>& detectors,
                                 const std::filesystem::path& out);

}  // namespace decant::cli
