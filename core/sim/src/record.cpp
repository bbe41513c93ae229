#include "decant/sim/record.h"

#include <chrono>

#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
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
    dataset::AsyncSequenceWriter async(&writer);
    for (int k = 0; k < frames; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      sensors::Frame frame = world.Capture();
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
  return result;
}

int MakeDataset(const DatasetOptions& options) {
  options.config.Validate();
  if (options.sequences < 1 || options.sequences > 100000) {
    throw InputError("--sequences " + std::to_string(options.sequences) + ": expected 1..100000");
  }
  namespace fs = std::filesystem;
  if (fs::exists(options.out / "dataset.json") && !options.overwrite) {
    throw InputError("dataset '" + options.out.string() + "' already exists");
  }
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
  for (const auto& d : targets)
    built.emplace_back(d);

  std::mt19937_64 rng(options.seed ^ 0xDA7A5E7ULL);
  nlohmann::json index = nlohmann::json::array();
  int frames = 0;
  for (int i = 0; i < options.sequences; ++i) {
    const double initials[] = {300.0, 350.0, 400.0};
    const double initial = initials[std::uniform_int_distribution<int>(0, 2)(rng)];
    std::vector<double> targets_ml;
    for (double t = 100.0; t <= 300.0 && t <= initial - 100.0; t += 50.0)
      targets_ml.push_back(t);
    const double target =
        targets_ml[std::uniform_int_distribution<std::size_t>(0, targets_ml.size() - 1)(rng)];
    RecordOptions r;
    r.config = options.config;
    r.target = built[i % 3];
    r.source = source;
    r.initial_ml = initial;
    r.target_ml = target;
    r.seconds = options.seconds;
    r.seed = rng();
    r.policy = "scripted";
    char name[32];
    std::snprintf(name, sizeof name, "seq_%04d", i);
    r.out = options.out / name;
    r.overwrite = options.overwrite;
    const RecordResult result = RecordSequence(r);
    frames += result.frames;
    index.push_back({{"sequence", name},
                     {"container", r.target->definition().id},
                     {"initial_ml", initial},
                     {"target_ml", target},
                     {"final_target_ml", result.final_target_ml},
                     {"spilled_ml", result.spilled_ml},
                     {"frames", result.frames}});
    dataset::WriteFileAtomically(
        options.out / "dataset.json",
        nlohmann::json{{"format_version", 1}, {"sequences", index}}.dump(2) + "\n");
    if (options.progress) options.progress(i + 1, options.sequences);
  }
  return frames;
}

}  // namespace decant::sim
