// What every decant-cli subcommand shares: the --json contract and exit statuses (DESIGN.md):
// with --json, exactly one JSON object on stdout; 0 ok, 2 usage error, 3 bad input (message on
// stderr; with --json also {"error": {"status", "kind", "message"}} on stdout), 1 internal error.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "decant/base/json_file.h"  // OptionalJson
#include "decant/estimation/model_based.h"
#include "decant/geometry/container.h"

namespace decant::cli {

enum ExitStatus : int { kOk = 0, kInternalError = 1, kUsageError = 2, kBadInput = 3 };

// Output of one subcommand: the JSON object, and how to print it for a person.
struct Output {
  nlohmann::json json = nlohmann::json::object();
  std::string text;  // printed without --json; when empty, the JSON is pretty-printed instead
};

// A subcommand's body. It throws decant::InputError for bad input.
using Action = std::function<Output()>;

// A built-in container by id; throws InputError naming the id when there is none.
geometry::Container BuiltinContainer(const std::string& id);

// The target-container options shared by `sim record` and `pour`: --container ID, or
// --container-mesh FILE with --scale and --up.
struct TargetChoice {
  std::string id, mesh, up = "z";
  double scale = 1.0;

  // Throws CLI::ValidationError unless exactly one of the two was given; InputError for a bad mesh.
  geometry::Container Load() const;
};
void AddTargetOptions(CLI::App* command, TargetChoice* choice);

// The model-based observation's table: a file (--observation, from train-observation), or the
// numbers given one by one (--liquid-given-liquid, --liquid-given-not, --label-edge-px,
// --liquid-given-edge), the paper's by default.
struct ObservationChoice {
  estimation::ObservationTable table;
  std::string file;
  // The table to use; throws InputError naming the file or the field.
  estimation::ObservationTable Resolve() const;
};
void AddObservationOptions(CLI::App* command, ObservationChoice* choice);

// The filter's settings beside an outflow prior (--outflow-weight, --likelihood-scale); unset,
// the command's default (estimation::kDefaultOutflowWeight, engine::DefaultLikelihoodScale, or
// what a replayed pour ran with).
struct OutflowFilterChoice {
  std::optional<double> weight, likelihood_scale;
  // What a filter with the prior `outflow` (empty: none) runs with: as given, else the default.
  double Weight() const;
  double LikelihoodScale(const std::filesystem::path& outflow) const;
};
void AddOutflowFilterOptions(CLI::App* command, OutflowFilterChoice* choice);

// Registers the flag `--json` on `command` and sets its callback to run `action` and print.
void Bind(CLI::App* command, Action action);

// Runs the parsed command line; maps exceptions to exit statuses.
int Run(CLI::App& app, int argc, char** argv);

}  // namespace decant::cli
