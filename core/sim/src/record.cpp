#include "decant/sim/record.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <numeric>
#include <random>
#include <thread>

#include "decant/base/error.h"
#include "decant/base/version.h"
#include "decant/dataset/async_writer.h"
#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"
#include "decant/sim/policy.h"
#include "decant/sim/world.h"

namespace decant::sim {

void RecordOptions::Validate() const {
  config.Validate();
  if (!target || !source) throw InputError("record: a target and a source container are required");
  if (pour_seconds != 0.0 && !(pour_seconds >= seconds && pour_seconds <= 600.0)) {
    throw InputError("pour_seconds " + std::to_string(pour_seconds) +
                     ": expected 0 (the recording's seconds) or seconds..600");
  }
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
  const auto policy =
      MakePolicy(options.policy, options.source->cavity(), options.initial_ml, options.target_ml,
                 options.pour_seconds > 0.0 ? options.pour_seconds : options.seconds, options.seed);
  dataset::WriterOptions writer_options;
  writer_options.overwrite = options.overwrite;
  writer_options.png_compression = options.png_compression;
  dataset::SequenceMeta meta = world.Meta(options.target_ml);
  meta.producer["policy"] = options.policy;
  if (!options.store_noise) meta.sensor_noise = world.noise().noise();
  // A mesh target travels with the recording: a sequence names only files inside itself.
  const std::filesystem::path target_mesh = dataset::TakeTargetMesh(meta);
  dataset::SequenceWriter writer(options.out, meta, writer_options);
  if (!target_mesh.empty())
    dataset::CopyIntoSequence(options.out, target_mesh,
                              meta.truth["target_mesh"].get<std::string>());
  // Truth for localisation: which RGB pixels see into the target, see its outside, or neither.
  {
    std::vector<uchar> png;
    if (!sensors::EncodeImage(".png", world.TargetRegions(), png))
      throw InputError("cannot encode the truth regions' PNG");
    dataset::WriteFileAtomically(options.out / "truth_regions.png",
                                 std::string(png.begin(), png.end()));
  }
  const int frames =
      static_cast<int>(std::lround(options.seconds * options.config.rig.frame_rate_hz));
  RecordResult result;
  double render_s = 0.0;
  {
    // Frames are encoded and written on the writer's threads while the next one is made.
    dataset::AsyncSequenceWriter async(&writer, /*max_queue=*/4, /*encoders=*/2);
    for (int k = 0; k < frames; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      sensors::Frame frame = options.store_noise ? world.Capture() : world.CaptureNoiseFree();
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
  if (jobs < 1 || jobs > 64)
    throw InputError("--jobs " + std::to_string(jobs) + ": expected 1..64");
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
    if (d.id == geometry::kSourceCupId) source.emplace(d);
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
      {"source", geometry::kSourceCupId},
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
  std::map<std::string, nlohmann::json> finished;  // by sequence name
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
    if (old.contains("sequences") && old["sequences"].is_array()) {
      for (const auto& e : old["sequences"]) {
        if (e.contains("sequence") && e["sequence"].is_string()) finished[e["sequence"]] = e;
      }
    }
  }
  const int frames_each =
      static_cast<int>(std::lround(options.seconds * options.config.rig.frame_rate_hz));
  const long long frames_total = static_cast<long long>(frames_each) * options.sequences;

  // Every sequence's recipe, drawn in order up front: a resumed or parallel run makes the same.
  struct Planned {
    std::string name;
    double initial_ml = 0.0, target_ml = 0.0;
    std::uint64_t seed = 0;
  };
  std::vector<Planned> plan(options.sequences);
  std::mt19937_64 rng(options.seed ^ 0xDA7A5E7ULL);
  for (int i = 0; i < options.sequences; ++i) {
    const double initials[] = {300.0, 350.0, 400.0};
    Planned& p = plan[i];
    p.initial_ml = initials[std::uniform_int_distribution<int>(0, 2)(rng)];
    p.target_ml = 250.0;
    if (!paper) {
      std::vector<double> targets_ml;
      for (double t = 100.0; t <= 300.0 && t <= p.initial_ml - 100.0; t += 50.0)
        targets_ml.push_back(t);
      p.target_ml =
          targets_ml[std::uniform_int_distribution<std::size_t>(0, targets_ml.size() - 1)(rng)];
    }
    p.seed = rng();
    char name[32];
    std::snprintf(name, sizeof name, "seq_%04d", i);
    p.name = name;
  }

  fs::create_directories(options.out);
  std::mutex mutex;  // guards finished, the index file, the counts and the progress callback
  auto write_index = [&](bool complete) {
    nlohmann::json sequences = nlohmann::json::array(), train = nlohmann::json::array(),
                   test = nlohmann::json::array();
    for (const auto& [name, e] : finished) {  // in name order
      sequences.push_back(e);
      (e["split"] == "test" ? test : train).push_back(name);
    }
    dataset::WriteFileAtomically(index_path, nlohmann::json{{"format_version", 2},
                                                            {"recipe", recipe},
                                                            {"complete", complete},
                                                            {"train", train},
                                                            {"test", test},
                                                            {"sequences", sequences}}
                                                     .dump(2) +
                                                 "\n");
  };

  DatasetResult result;
  std::vector<int> todo;
  for (int i = 0; i < options.sequences; ++i) {
    const auto it = finished.find(plan[i].name);
    bool whole = false;
    if (it != finished.end()) {
      try {  // finished in an earlier run: kept if it reads whole
        whole = dataset::SequenceReader(options.out / plan[i].name).frame_count() == frames_each;
      } catch (const InputError&) {
      }
      if (!whole) finished.erase(it);
    }
    if (whole) {
      ++result.resumed;
      result.frames += frames_each;
    } else {
      todo.push_back(i);
    }
  }
  if (options.progress) options.progress(result.frames, frames_total, 0);

  // Sequences are made `jobs` at a time, one per core: a recording alone keeps about one and a
  // half cores busy, two keep both.
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  long long in_flight = 0;  // frames written of the sequences under way
  auto work = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      {
        std::lock_guard lock(mutex);
        if (error) return;
      }
      const int i = todo[k];
      const Planned& p = plan[i];
      try {
        RecordOptions r;
        r.config = options.config;
        r.target = built[i % 3];
        r.source = source;
        r.initial_ml = p.initial_ml;
        r.target_ml = p.target_ml;
        r.seconds = options.seconds;
        r.seed = p.seed;
        r.policy = "scripted";
        r.out = options.out / p.name;
        r.overwrite = true;  // a sequence of this dataset left unfinished, or --overwrite
        int written = 0;     // of this sequence
        r.progress = [&, i](int done, int) {
          std::lock_guard lock(mutex);
          in_flight += done - written;
          written = done;
          if (options.progress) options.progress(result.frames + in_flight, frames_total, i);
        };
        const RecordResult recorded = RecordSequence(r);
        std::lock_guard lock(mutex);
        in_flight -= written;
        result.frames += recorded.frames;
        finished[p.name] = {{"sequence", p.name},
                            {"container", r.target->definition().id},
                            {"initial_ml", p.initial_ml},
                            {"target_ml", p.target_ml},
                            {"seed", p.seed},
                            {"split", split[i]},
                            {"final_target_ml", recorded.final_target_ml},
                            {"spilled_ml", recorded.spilled_ml},
                            {"frames", recorded.frames},
                            {"bytes", recorded.bytes}};
        write_index(false);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!error) error = std::current_exception();
        return;
      }
    }
  };
  {
    std::vector<std::thread> workers;
    const int jobs = std::min<int>(options.jobs, static_cast<int>(todo.size()));
    for (int j = 1; j < jobs; ++j)
      workers.emplace_back(work);
    work();
    for (auto& t : workers)
      t.join();
  }
  if (error) std::rethrow_exception(error);
  write_index(true);
  result.sequences = options.sequences;
  result.bytes = dataset::DirectoryBytes(options.out);
  result.seconds_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace decant::sim
