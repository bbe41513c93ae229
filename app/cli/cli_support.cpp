#include "cli/cli_support.h"

#include <iostream>
#include <memory>
#include <string_view>

#include "decant/base/error.h"
#include "decant/base/number_format.h"
#include "decant/base/resources.h"
#include "decant/engine/engine.h"
#include "decant/estimation/outflow.h"

namespace decant::cli {
namespace {

// Set by the chosen subcommand's callback; run after parsing so errors map to statuses here.
struct Pending {
  Action action;
  bool json = false;
};
Pending& pending() {
  static Pending p;
  return p;
}

// With --json, a failure is one JSON object on stdout too, so a script parsing stdout always
// gets an object: {"error": {"status": 3, "kind": "bad input", "message": "..."}}.
bool JsonAsked(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]) == "--json") return true;
  return false;
}

int Fail(bool json, int status, const std::string& message, bool print = true) {
  if (print) std::cerr << "decant-cli: " << message << std::endl;
  if (json) {
    const char* kind = status == kBadInput     ? "bad input"
                       : status == kUsageError ? "usage"
                                               : "internal";
    std::cout << nlohmann::json{{"error",
                                 {{"status", status}, {"kind", kind}, {"message", message}}}}
                     .dump()
              << std::endl;
  }
  return status;
}

}  // namespace

geometry::Container BuiltinContainer(const std::string& id) {
  return geometry::ReadCatalogContainer(FindResourceDir() / "containers", id);
}

estimation::ObservationTable ObservationChoice::Resolve() const {
  if (!file.empty()) return estimation::ObservationTable::Load(file);
  table.Validate();
  return table;
}

double OutflowFilterChoice::Weight() const {
  return weight.value_or(estimation::kDefaultOutflowWeight);
}

double OutflowFilterChoice::LikelihoodScale(const std::filesystem::path& outflow) const {
  return likelihood_scale.value_or(engine::DefaultLikelihoodScale(outflow));
}

void AddOutflowFilterOptions(CLI::App* cmd, OutflowFilterChoice* choice) {
  cmd->add_option("--outflow-weight", choice->weight,
                  "How much of the filter's mass follows the outflow prior each frame (default " +
                      Shortest(estimation::kDefaultOutflowWeight) + ")")
      ->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--likelihood-scale", choice->likelihood_scale,
                  "The observation's log-likelihood scaled by this: successive frames' readings "
                  "are not independent (default: " +
                      Shortest(estimation::kOutflowLikelihoodScale) +
                      " with an outflow prior, 1 without, the paper's filter)")
      ->check(CLI::Range(0.001, 1.0));
}

void AddObservationOptions(CLI::App* cmd, ObservationChoice* choice) {
  estimation::ObservationTable* t = &choice->table;
  auto* file = cmd->add_option("--observation", choice->file,
                               "An observation table JSON (decant-cli train-observation; default: "
                               "the paper's 90/10, 20/80)");
  std::vector<CLI::Option*> numbers;
  numbers.push_back(cmd->add_option("--liquid-given-liquid", t->liquid_given_liquid,
                                    "P(labelled liquid | liquid expected) (the paper: 0.9)")
                        ->check(CLI::Range(0.001, 0.999))
                        ->capture_default_str());
  numbers.push_back(cmd->add_option("--liquid-given-not", t->liquid_given_not,
                                    "P(labelled liquid | none expected) (the paper: 0.2)")
                        ->check(CLI::Range(0.001, 0.999))
                        ->capture_default_str());
  numbers.push_back(
      cmd->add_option(
             "--label-edge-px", t->edge_px,
             "Pixels round the expected liquid where a label's blur is scored apart; 0 off")
          ->check(CLI::Range(0, 10))
          ->capture_default_str());
  numbers.push_back(
      cmd->add_option("--liquid-given-edge", t->liquid_given_edge,
                      "P(labelled liquid | within --label-edge-px of the expected liquid)")
          ->check(CLI::Range(0.001, 0.999))
          ->capture_default_str());
  for (CLI::Option* n : numbers)
    file->excludes(n);
}

void AddTargetOptions(CLI::App* cmd, TargetChoice* t) {
  auto* c = cmd->add_option("--container", t->id, "Built-in target container id");
  auto* m =
      cmd->add_option("--container-mesh", t->mesh, "A target container as a closed solid mesh");
  c->excludes(m);
  cmd->add_option("--scale", t->scale, "Scale of --container-mesh (0.001 for millimetres)")
      ->needs(m);
  cmd->add_option("--up", t->up, "Up axis of --container-mesh")
      ->check(CLI::IsMember({"z", "y"}))
      ->needs(m);
}

geometry::Container TargetChoice::Load() const {
  if (id.empty() == mesh.empty())
    throw CLI::ValidationError("give one of --container and --container-mesh");
  if (mesh.empty()) return BuiltinContainer(id);
  geometry::MeshLoadOptions load;
  load.scale = scale;
  load.up = geometry::ParseUpAxis(up);
  return geometry::Container::FromMeshFile(mesh, load);
}

void Bind(CLI::App* command, Action action) {
  auto json = std::make_shared<bool>(false);
  command->add_flag("--json", *json, "Print exactly one JSON object on stdout");
  command->callback([command, json, action = std::move(action)]() {
    // A command that is also a parent (`calibrate` and `calibrate intrinsics`) runs only when
    // none of its subcommands was given.
    if (!command->get_subcommands().empty()) return;
    pending().action = action;
    pending().json = *json;
  });
}

int Run(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return Fail(JsonAsked(argc, argv), kUsageError, e.what(), false);
  }
  if (!pending().action) {
    std::cerr << app.help();
    return Fail(JsonAsked(argc, argv), kUsageError, "no subcommand", false);
  }
  try {
    const Output out = pending().action();
    if (pending().json || out.text.empty()) {
      std::cout << out.json.dump(pending().json ? -1 : 2) << std::endl;
    } else {
      std::cout << out.text;
    }
    return kOk;
  } catch (const InputError& e) {
    return Fail(pending().json, kBadInput, e.what());
  } catch (const CLI::Error& e) {
    return Fail(pending().json, kUsageError, e.what());
  } catch (const std::exception& e) {
    return Fail(pending().json, kInternalError, std::string("internal error: ") + e.what());
  }
}

}  // namespace decant::cli
