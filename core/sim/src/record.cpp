#include "decant/sim/record.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <numeric>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/base/version.h"
#include "decant/dataset/async_writer.h"
#include "decant/dataset/sequence.h"
#include "decant/sim/policy.h"
#include "decant/sim/world.h"

namespace decant::sim {

void RecordOptions::Validate() const {
  config.Validate();
  if (!target || !source) throw InputError("record: a target and a source container are required");
  if (!(seconds > 0.0 && seconds <= 600.0)) {
    throw InputError("--seconds " + std::to_string(seconds) + ": expected 0 < seconds <= 600");
  }
  if (!(initial_ml > 0.0 && initial_ml <= source->cavity().capacity_ml())) {
    throw InputError("--initial-ml " + std::to_string(initial_ml) +
                     ": expected 0 < initial <= " + std::to_string(source->cavity().capacity_ml()) +
                     " ml (the source cup's capacity)");
  }
  if (!(target_ml >= 0.0 && target_ml <= initial_ml)) {
    throw InputError("--target-ml " + std::to_string(target_ml) +
                     ": expected 0 <= target <= the initial volume");
  }
  if (out.empty()) throw InputError("--out: an output directory is required");
}

RecordResult RecordSequence(const RecordOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  World world(options.config, *options.target, *options.source, options.initial_ml, options.seed);
  const auto policy = MakePolicy(options.policy, options.source->cavity(), options.initial_ml,
                                 options.target_ml, options.seconds, options.seed);
  dataset::WriterOptions writer_options;
  writer_options.overwrite = options.overwrite;
  writer_options.png_compression = options.png_compression;
  dataset::SequenceMeta meta = world.Meta(options.target_ml);
  meta.producer["policy"] = options.policy;
  if (!options.store_noise) meta.sensor_noise = world.noise().noise();
  dataset::SequenceWriter writer(options.out, meta, writer_options);
  // Truth for localisation: which RGB pixels see into the target, see its outside, or neither.
  {
    std::vector<uchar> png;
    cv::imencode(".png", world.TargetRegions(), png);
    dataset::WriteFileAtomically(options.out / "truth_regions.png",
                                 std::string(png.begin(), png.end()));
  }
  const int frames =
      static_cast<int>(std::lround(options.seconds * options.config.rig.frame_rate_hz));
  RecordResult result;
  double render_s = 0.0;
  {
    // Frames are encoded and written on the writer's threads while the next one is made.
    dataset::AsyncSequenceWriter async(&writer);
    for (int k = 0; k < frames; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      sensors::Frame frame = world.CaptureNoiseFree();
      if (options.store_noise)
        world.noise().Apply(frame.index, &frame.rgb, &frame.depth_mm, &frame.thermal);
      PolicyInput input;
      input.time_s = world.time_s();
      input.tilt_rad = world.tilt_rad();
      input.truth = &world.truth();
      const double command = policy->TiltVelocity(input);
      world.Advance(command);
      render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      async.Push(std::move(frame));
      if (options.progress) options.progress(k + 1, frames);
    }
    async.Finish();
  }
  const PourState& s = world.truth();
  meta.producer["outcome"] = {{"final_target_ml", s.target_ml},
                              {"spilled_ml", s.spilled_ml},
                              {"final_source_ml", s.source_ml},
                              {"frames", frames}};
  writer.UpdateMeta(meta);
  result.frames = frames;
  result.final_target_ml = s.target_ml;
  result.spilled_ml = s.spilled_ml;
  result.final_source_ml = s.source_ml;
  result.render_seconds = render_s;
  result.seconds_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.bytes = dataset::DirectoryBytes(options.out);
  return result;
}

void DatasetOptions::Validate() const {
  config.Validate();
  if (preset != "mixed" && preset != "paper")
    throw InputError("--preset '" + preset + "': expected mixed or paper");
  if (sequences < 1 || sequences > 100000) {
    throw InputError("--sequences " + std::to_string(sequences) + ": expected 1..100000");
  }
  if (!(seconds > 0.0 && seconds <= 600.0)) {
    throw InputError("--seconds " + std::to_string(seconds) + ": expected 0 < seconds <= 600");
  }
  if (!(test_fraction >= 0.0 && test_fraction < 1.0))
    throw InputError("test fraction " + std::to_string(test_fraction) + ": expected [0, 1)");
  if (out.empty()) throw InputError("--out: a dataset directory is required");
}

DatasetResult MakeDataset(const DatasetOptions& options) {
  options.Validate();
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  const auto catalog = geometry::ReadContainerCatalog(options.resources / "containers");
  std::vector<geometry::ContainerDefinition> targets;
  std::optional<geometry::Container> source;
  for (const auto& d : catalog) {
    if (d.id == "small_bowl" || d.id == "tan_mug" || d.id == "redgray_mug") targets.push_back(d);
    if (d.id == "source_cup") source.emplace(d);
  }
  if (targets.size() != 3 || !source)
    throw InputError("dataset: the built-in containers are missing");
  std::vector<geometry::Container> built;
  nlohmann::json container_ids = nlohmann::json::array();
  for (const auto& d : targets) {
    built.emplace_back(d);
    container_ids.push_back(d.id);
  }
  const bool paper = options.preset == "paper";
  const nlohmann::json recipe = {
      {"preset", options.preset},
      {"sequences", options.sequences},
      {"seed", options.seed},
      {"seconds", options.seconds},
      {"frame_rate_hz", options.config.rig.frame_rate_hz},
      {"targets_in_turn", container_ids},
      {"source", "source_cup"},
      {"initial_ml", {300.0, 350.0, 400.0}},
      {"target_ml", paper ? nlohmann::json(250.0)
                          : nlohmann::json("100..300 in steps of 50, at least 100 below initial")},
      {"policy", "scripted"},
      {"test_fraction", options.test_fraction},
      {"software_version", SoftwareVersion()},
      {"sim_config", options.config.ToJson()}};

  // The split: a fixed share of the sequences, chosen at random, for testing.
  std::vector<int> order(options.sequences);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 split_rng(options.seed ^ 0x5E117ULL);
  std::shuffle(order.begin(), order.end(), split_rng);
  const int tests = static_cast<int>(std::lround(options.test_fraction * options.sequences));
  std::vector<std::string> split(options.sequences, "train");
  for (int k = 0; k < tests; ++k)
    split[order[k]] = "test";

  // An earlier run of the same recipe is resumed; another is refused.
  nlohmann::json index = nlohmann::json::array();
  const fs::path index_path = options.out / "dataset.json";
  if (fs::exists(index_path) && !options.overwrite) {
    std::ifstream in(index_path);
    nlohmann::json old;
    try {
      old = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw InputError("'" + index_path.string() + "': not valid JSON (" + e.what() +
                       "); use --overwrite to make the dataset again");
    }
    if (!old.contains("recipe") || old["recipe"] != recipe) {
      throw InputError("dataset '" + options.out.string() +
                       "' was made with another recipe (preset, seed, sequences, seconds, "
                       "configuration or software version); use another --out, or --overwrite");
    }
    if (old.contains("sequences") && old["sequences"].is_array()) index = old["sequences"];
  }
  const int frames_each =
      static_cast<int>(std::lround(options.seconds * options.config.rig.frame_rate_hz));
  const long long frames_total = static_cast<long long>(frames_each) * options.sequences;

  auto write_index = [&](bool complete) {
    nlohmann::json train = nlohmann::json::array(), test = nlohmann::json::array();
    for (const auto& e : index)
      (e["split"] == "test" ? test : train).push_back(e["sequence"]);
    dataset::WriteFileAtomically(index_path, nlohmann::json{{"format_version", 2},
                                                            {"recipe", recipe},
                                                            {"complete", complete},
                                                            {"train", train},
                                                            {"test", test},
                                                            {"sequences", index}}
                                                     .dump(2) +
                                                 "\n");
  };
  fs::create_directories(options.out);

  DatasetResult result;
  std::mt19937_64 rng(options.seed ^ 0xDA7A5E7ULL);
  for (int i = 0; i < options.sequences; ++i) {
    // Every draw is made whether or not the sequence is kept, so a resumed run makes the same.
    const double initials[] = {300.0, 350.0, 400.0};
    const double initial = initials[std::uniform_int_distribution<int>(0, 2)(rng)];
    double target = 250.0;
    if (!paper) {
      std::vector<double> targets_ml;
      for (double t = 100.0; t <= 300.0 && t <= initial - 100.0; t += 50.0)
        targets_ml.push_back(t);
      target =
          targets_ml[std::uniform_int_distribution<std::size_t>(0, targets_ml.size() - 1)(rng)];
    }
    const std::uint64_t seed = rng();
    char name[32];
    std::snprintf(name, sizeof name, "seq_%04d", i);
    const fs::path dir = options.out / name;
    if (i < static_cast<int>(index.size())) {
      // Finished in an earlier run: kept if it reads whole.
      bool whole = false;
      try {
        whole = index[i]["sequence"] == name &&
                dataset::SequenceReader(dir).frame_count() == frames_each;
      } catch (const InputError&) {
      }
      if (whole) {
        ++result.resumed;
        result.frames += frames_each;
        if (options.progress) options.progress(result.frames, frames_total, i);
        continue;
      }
      index.erase(index.begin() + i, index.end());
    }
    RecordOptions r;
    r.config = options.config;
    r.target = built[i % 3];
    r.source = source;
    r.initial_ml = initial;
    r.target_ml = target;
    r.seconds = options.seconds;
    r.seed = seed;
    r.policy = "scripted";
    r.out = dir;
    r.overwrite = true;  // a sequence of this dataset left unfinished, or --overwrite
    const long long before = result.frames;
    r.progress = [&](int done, int) {
      if (options.progress) options.progress(before + done, frames_total, i);
    };
    const RecordResult recorded = RecordSequence(r);
    result.frames += recorded.frames;
    index.push_back({{"sequence", name},
                     {"container", r.target->definition().id},
                     {"initial_ml", initial},
                     {"target_ml", target},
                     {"seed", seed},
                     {"split", split[i]},
                     {"final_target_ml", recorded.final_target_ml},
                     {"spilled_ml", recorded.spilled_ml},
                     {"frames", recorded.frames},
                     {"bytes", recorded.bytes}});
    write_index(false);
  }
  write_index(true);
  result.sequences = options.sequences;
  result.bytes = dataset::DirectoryBytes(options.out);
  result.seconds_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace decant::sim
