#include <algorithm>
#include <memory>
#include <optional>
#include <sstream>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/geometry/container.h"
#include "decant/sim/record.h"

namespace decant::cli {
namespace {

sim::SimConfig LoadConfig(const std::string& path) {
  return path.empty() ? sim::SimConfig{} : sim::SimConfig::Load(path);
}

void AddRecord(CLI::App* sim) {
  CLI::App* cmd = sim->add_subcommand("record", "Simulate and record one pour as a sequence");
  struct Args {
    TargetChoice target;
    std::string policy = "scripted", out, config;
    double initial_ml = 350.0, target_ml = 150.0, seconds = 25.0;
    std::uint64_t seed = 0;
    bool overwrite = false, store_noise = false, no_thermal = false;
  };
  auto a = std::make_shared<Args>();
  AddTargetOptions(cmd, &a->target);
  cmd->add_option("--initial-ml", a->initial_ml, "Liquid in the source cup at the start, ml")
      ->required();
  cmd->add_option("--target-ml", a->target_ml, "Amount to pour, ml")->required();
  cmd->add_option("--seconds", a->seconds, "Length of the recording, s")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of every random choice")->required();
  cmd->add_option("--out", a->out, "Sequence directory to write")->required();
  cmd->add_option("--policy", a->policy, "scripted (open loop, randomised) or oracle (true volume)")
      ->check(CLI::IsMember({"scripted", "oracle"}))
      ->capture_default_str();
  cmd->add_option("--config", a->config,
                  "Simulator configuration JSON (see `decant-cli sim config`)");
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing sequence in --out");
  cmd->add_flag("--store-noise", a->store_noise,
                "Store the images with their sensor noise, as a real rig's are (default: "
                "noise-free, the noise named in meta.json and added back on read; both read the "
                "same, bit for bit)");
  cmd->add_flag("--no-thermal", a->no_thermal,
                "A rig with no thermal camera: no thermal images are rendered or recorded");
  Bind(cmd, [a]() {
    sim::RecordOptions r;
    r.config = LoadConfig(a->config);
    if (a->no_thermal) r.config.rig.has_thermal = false;
    r.target = a->target.Load();
    r.source = BuiltinContainer(geometry::kSourceCupId);
    r.initial_ml = a->initial_ml;
    r.target_ml = a->target_ml;
    r.seconds = a->seconds;
    r.seed = a->seed;
    r.policy = a->policy;
    r.out = a->out;
    r.overwrite = a->overwrite;
    r.store_noise = a->store_noise;
    ProgressBar bar("recording");
    r.progress = [&bar](int done, int total) { bar.Update(done, total); };
    const sim::RecordResult result = sim::RecordSequence(r);
    bar.Finish();
    Output out;
    out.json = {{"frames", result.frames},
                {"final_target_ml", result.final_target_ml},
                {"spilled_ml", result.spilled_ml},
                {"final_source_ml", result.final_source_ml},
                {"seconds_wall", result.seconds_wall},
                {"seconds_render", result.render_seconds},
                {"bytes", result.bytes},
                {"sequence", a->out}};
    std::ostringstream text;
    text << "wrote " << result.frames << " frames (" << result.bytes / 1e6 << " MB) to " << a->out
         << " in " << result.seconds_wall << " s\n"
         << "poured " << result.final_target_ml << " ml into " << r.target->definition().id
         << " (target " << a->target_ml << " ml), spilled " << result.spilled_ml << " ml\n";
    out.text = text.str();
    return out;
  });
}

void AddDataset(CLI::App* sim) {
  CLI::App* cmd = sim->add_subcommand(
      "dataset", "Simulate a dataset of pours (resumable: run it again after an interruption)");
  struct Args {
    std::string preset = "mixed";
    std::optional<int> sequences;
    std::uint64_t seed = 0;
    std::optional<double> seconds;
    int jobs = 2;
    std::string out, config;
    bool overwrite = false, no_thermal = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--preset", a->preset,
                  "mixed (targets 100-300 ml) or paper (the paper's 279 pours of 25 s, each "
                  "attempting 250 ml from 300/350/400 ml)")
      ->check(CLI::IsMember({"mixed", "paper"}))
      ->capture_default_str();
  cmd->add_option("--sequences", a->sequences, "How many pours (default: paper 279, mixed 6)");
  cmd->add_option("--seed", a->seed, "Seed of every random choice")->capture_default_str();
  cmd->add_option("--out", a->out, "Dataset directory")->required();
  cmd->add_option("--seconds", a->seconds, "Length of each pour, s (default 25)");
  cmd->add_option("--config", a->config, "Simulator configuration JSON");
  cmd->add_option("--jobs", a->jobs, "Sequences made at once (one per core)")
      ->capture_default_str();
  cmd->add_flag("--overwrite", a->overwrite,
                "Make the dataset again (default: resume one of the same recipe)");
  cmd->add_flag("--no-thermal", a->no_thermal,
                "Rigs with no thermal camera (colour only: such pours cannot be thermally "
                "labelled)");
  Bind(cmd, [a]() {
    sim::DatasetOptions d;
    d.config = LoadConfig(a->config);
    if (a->no_thermal) d.config.rig.has_thermal = false;
    d.preset = a->preset;
    d.sequences = a->sequences.value_or(a->preset == "paper" ? 279 : 6);
    d.seed = a->seed;
    d.seconds = a->seconds.value_or(25.0);
    d.out = a->out;
    d.resources = FindResourceDir();
    d.overwrite = a->overwrite;
    d.jobs = a->jobs;
    ProgressBar bar("dataset");
    d.progress = [&bar, n = d.sequences](long long done, long long total, int sequence) {
      // Frames (at most 100000 sequences of 600 s at 30 Hz: an int holds them).
      bar.Update(static_cast<int>(done), static_cast<int>(total),
                 "sequence " + std::to_string(sequence + 1) + "/" + std::to_string(n));
    };
    const sim::DatasetResult r = sim::MakeDataset(d);
    bar.Finish();
    Output out;
    out.json = {{"sequences", r.sequences},
                {"resumed", r.resumed},
                {"frames", r.frames},
                {"bytes", r.bytes},
                {"bytes_per_sequence", r.bytes / std::max(1, r.sequences)},
                {"seconds_wall", r.seconds_wall},
                {"preset", d.preset},
                {"dataset", a->out}};
    std::ostringstream text;
    text << "wrote " << r.sequences << " sequences (" << r.frames << " frames, " << r.bytes / 1e9
         << " GB) to " << a->out << " in " << r.seconds_wall << " s";
    if (r.resumed > 0) text << " (" << r.resumed << " kept from an earlier run)";
    text << "\n";
    out.text = text.str();
    return out;
  });
}

void AddCalibration(CLI::App* sim) {
  CLI::App* cmd =
      sim->add_subcommand("calibration", "Render heated-checkerboard RGB/thermal pairs");
  struct Args {
    int views = 12;
    std::uint64_t seed = 0;
    std::string out, config;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--views", a->views, "How many board poses")->required();
  cmd->add_option("--seed", a->seed, "Seed")->required();
  cmd->add_option("--out", a->out, "Output directory")->required();
  cmd->add_option("--config", a->config, "Simulator configuration JSON");
  Bind(cmd, [a]() {
    sim::CalibrationOptions c;
    c.config = LoadConfig(a->config);
    c.views = a->views;
    c.seed = a->seed;
    c.out = a->out;
    sim::RenderCalibrationViews(c);
    Output out;
    out.json = {
        {"views", a->views}, {"out", a->out}, {"true_mapping", a->out + "/true_mapping.yaml"}};
    out.text = "wrote " + std::to_string(a->views) +
               " RGB/thermal pairs and true_mapping.yaml to " + a->out + "\n";
    return out;
  });
}

void AddConfig(CLI::App* sim) {
  CLI::App* cmd = sim->add_subcommand(
      "config", "Print the simulator's configuration (defaults, or --config merged)");
  auto path = std::make_shared<std::string>();
  cmd->add_option("--config", *path,
                  "A configuration to check and print with its defaults filled in");
  Bind(cmd, [path]() {
    Output out;
    out.json = LoadConfig(*path).ToJson();
    return out;
  });
}

}  // namespace

void AddSimCommand(CLI::App& app) {
  CLI::App* sim =
      app.add_subcommand("sim", "The simulated rig: record pours, datasets, calibration views");
  sim->require_subcommand(1);
  AddRecord(sim);
  AddDataset(sim);
  AddCalibration(sim);
  AddConfig(sim);
}

}  // namespace decant::cli
