// decant-cli train detector, detect, models: the colour detectors' training, running and listing.
#include <csignal>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/base/version.h"
#include "decant/dataset/catalog.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/detection.h"
#include "decant/eval/volume.h"
#include "decant/learning/detector_training.h"
#include "decant/learning/network_detector.h"
#include "decant/learning/volume_training.h"

namespace decant::cli {
namespace {
namespace fs = std::filesystem;

std::atomic<bool> g_interrupted{false};
extern "C" void OnInterrupt(int) {
  g_interrupted.store(true);
}

eval::SequenceContext Open(const fs::path& seq) {
  const dataset::SequenceReader probe(seq);
  return eval::SequenceContext(seq, eval::SequenceContainer(probe, FindResourceDir()));
}

fs::path ModelsDir() {
  return FindResourceDir() / "models";
}

// --init-from: the trained network (a shipped name or a directory) a run starts from, refused
// unless `same(its configuration, the one asked for)`, each named by `describe`; checked before
// any data are read, so a mismatch is refused in a second, not after minutes. The run's training
// options record where it came from and its weights' hash. Nothing when `init_from` is empty.
template <typename Net, typename Config, typename Same, typename Describe>
std::optional<Net> InitFrom(const std::string& init_from, const Config& want, Same same,
                            Describe describe, nlohmann::json* training) {
  if (init_from.empty()) return std::nullopt;
  const fs::path dir = learning::ResolveModel(init_from, ModelsDir());
  // Its model.json first: a network of another shape is refused without loading libtorch.
  if (const Config theirs = Net::ReadConfig(dir); !same(theirs, want))
    throw InputError("--init-from '" + dir.string() + "': a " + describe(theirs) + ", not the " +
                     describe(want) + " asked for");
  Net net = Net::Load(dir);
  (*training)["init_from"] = fs::absolute(dir).string();
  (*training)["init_from_weights"] = net.WeightsHash();
  return net;
}

// --resume without a checkpoint in `out`: refused before any data are read or libtorch is
// loaded, as the trainer itself would refuse it.
void RequireCheckpoint(bool resume, const std::string& out) {
  const fs::path json = fs::path(out) / "checkpoint.json";
  if (resume && !fs::is_regular_file(json))
    throw InputError("--resume: '" + json.string() + "' does not exist (nothing to resume)");
}

// The sequences under `root` that can be read, by name; the split is by sequence.
struct Split {
  std::vector<dataset::SequenceSummary> train, validation;
};
Split SplitDataset(const fs::path& root, double val_fraction, std::uint64_t seed) {
  std::vector<dataset::SequenceSummary> all;
  for (auto& s : dataset::ScanDataset(root))
    if (s.error.empty()) all.push_back(std::move(s));
  if (all.empty()) throw InputError("dataset '" + root.string() + "': no readable sequence");
  std::mt19937_64 rng(seed);
  for (std::size_t i = all.size(); i > 1; --i)
    std::swap(all[i - 1], all[rng() % i]);
  std::size_t n_val = static_cast<std::size_t>(std::lround(val_fraction * all.size()));
  if (val_fraction > 0 && n_val == 0 && all.size() > 1) n_val = 1;
  n_val = std::min(n_val, all.size() - 1);
  Split split;
  for (std::size_t i = 0; i < all.size(); ++i)
    (i < n_val ? split.validation : split.train).push_back(all[i]);
  auto by_name = [](const auto& a, const auto& b) { return a.name < b.name; };
  std::sort(split.train.begin(), split.train.end(), by_name);
  std::sort(split.validation.begin(), split.validation.end(), by_name);
  return split;
}

nlohmann::json StatsJson(const eval::DetectionStats& s) {
  return {{"frames", s.frames},
          {"ms_per_frame", s.ms_per_frame},
          {"ap_vs_thermal", OptionalJson(s.ap_vs_thermal)},
          {"ap_vs_truth", OptionalJson(s.ap_vs_truth)},
          {"iou_vs_truth", OptionalJson(s.iou_vs_truth)}};
}

// Runs a trainer with its progress on a bar and Ctrl-C asking it to stop at the next iteration
// (it then checkpoints; the run resumes with --resume).
using TrainProgressFn = std::function<void(const learning::DetectorTrainProgress&)>;
learning::DetectorTrainResult TrainInterruptibly(
    const std::string& what, bool quiet,
    const std::function<learning::DetectorTrainResult(const TrainProgressFn&,
                                                      const std::atomic<bool>*)>& train) {
  g_interrupted = false;
  auto previous = std::signal(SIGINT, OnInterrupt);
  ProgressBar bar("training " + what, quiet);
  learning::DetectorTrainResult r;
  try {
    r = train(
        [&](const learning::DetectorTrainProgress& p) {
          char extra[96];
          std::snprintf(extra, sizeof extra, "loss %.4f  %.2f it/s%s", p.loss, p.iterations_per_s,
                        p.pretraining ? "  (pre-training)" : "");
          bar.Update(p.iteration, p.iterations, extra);
        },
        &g_interrupted);
  } catch (...) {
    std::signal(SIGINT, previous);
    throw;
  }
  std::signal(SIGINT, previous);
  bar.Finish();
  return r;
}

// What every training command prints about its run (the command adds its own keys).
nlohmann::json TrainResultJson(const learning::DetectorTrainResult& r, const std::string& model,
                               double load_s) {
  return {{"model", model},
          {"iterations", r.iterations},
          {"cancelled", r.cancelled},
          {"resumed_from", r.resumed ? nlohmann::json(r.resumed_from) : nlohmann::json(nullptr)},
          {"seconds", r.seconds},
          {"seconds_per_iteration", r.seconds_per_iteration},
          {"seconds_loading", load_s},
          {"first_loss", r.loss.empty() ? 0.0 : r.loss.front()},
          {"final_loss", r.loss.empty() ? 0.0 : r.loss.back()}};
}

// The run's last line: where the model is, or how to resume.
std::string TrainResultText(const learning::DetectorTrainResult& r, const std::string& what,
                            const std::string& model) {
  std::ostringstream text;
  if (r.cancelled)
    text << "interrupted at iteration " << r.iterations << "; checkpoint in " << model
         << " (run again with --resume)\n";
  else
    text << "trained " << what << " for " << r.iterations << " iterations (" << r.seconds
         << " s); model in " << model << "\n";
  return text.str();
}

void AddTrainDetector(CLI::App* train) {
  CLI::App* cmd = train->add_subcommand(
      "detector", "Train a colour liquid detector on a dataset's thermal (or corrected) labels");
  struct Args {
    std::string dataset, out, arch = "lstm", init_from;
    learning::DetectorTrainOptions o;
    double val_fraction = 0.25;
    bool resume = false, quiet = false;
    int stride = 1;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATASET", a->dataset, "A folder of labelled sequences")->required();
  cmd->add_option("--arch", a->arch, "lstm (the paper's LSTM-CNN), cnn or mf")
      ->check(CLI::IsMember({"lstm", "cnn", "mf"}));
  cmd->add_option("--out", a->out, "The model directory to write")->required();
  cmd->add_option("--iterations", a->o.iterations, "Iterations in all, pre-training included");
  cmd->add_option("--seed", a->o.seed, "Seeds the weights, the split and the sampling");
  cmd->add_flag("--resume", a->resume, "Continue from the checkpoint in --out");
  cmd->add_option("--val-fraction", a->val_fraction, "Sequences held out for validation")
      ->check(CLI::Range(0.0, 0.9));
  cmd->add_option("--input-size", a->o.net.input_size_px, "Network input side, px (x8)");
  cmd->add_option("--batch", a->o.batch, "Clips per iteration");
  cmd->add_option("--unroll", a->o.unroll, "Frames per clip (LSTM, multi-frame)");
  cmd->add_option("--window", a->o.net.window, "Multi-frame window");
  cmd->add_option("--learning-rate", a->o.learning_rate, "Adam's (the paper's 1e-4)");
  cmd->add_option("--liquid-weight", a->o.liquid_weight, "Loss weight of liquid pixels");
  cmd->add_flag("!--no-augment", a->o.augment,
                "No mirroring or colour jitter of the training clips (default: both)");
  cmd->add_option("--pretrain-fraction", a->o.pretrain_fraction,
                  "Share of iterations on crops of liquid");
  cmd->add_option("--checkpoint-every-s", a->o.checkpoint_every_s, "Seconds between checkpoints");
  cmd->add_option("--threads", a->o.threads, "libtorch threads (0: all cores)");
  cmd->add_option("--init-from", a->init_from,
                  "Start from a trained detector's weights (a shipped name or a directory) of the "
                  "same architecture and input size: fine-tuning");
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  Bind(cmd, [a]() {
    a->o.net.arch = learning::DetectorArchFromString(a->arch);
    a->o.Validate();
    RequireCheckpoint(a->resume, a->out);
    nlohmann::json training = a->o.ToJson();
    std::optional<learning::DetectorNet> start = InitFrom<learning::DetectorNet>(
        a->init_from, a->o.net,
        [](const learning::DetectorConfig& c, const learning::DetectorConfig& w) {
          return c.arch == w.arch && c.input_size_px == w.input_size_px && c.window == w.window;
        },
        [](const learning::DetectorConfig& c) {
          return std::string(learning::ToString(c.arch)) + " network of " +
                 std::to_string(c.input_size_px) + " px (window " + std::to_string(c.window) + ")";
        },
        &training);
    const auto t0 = std::chrono::steady_clock::now();
    const Split split = SplitDataset(a->dataset, a->val_fraction, a->o.seed);
    std::vector<learning::DetectorSequence> data;
    nlohmann::json ids = nlohmann::json::array(), val_ids = nlohmann::json::array();
    {
      ProgressBar bar("loading", a->quiet);
      int done = 0;
      for (const auto& s : split.train) {
        const eval::SequenceContext context = Open(s.dir);
        if (!context.has_labels())
          throw InputError("sequence '" + s.dir.string() +
                           "': no labels (run `decant-cli label` on it first)");
        data.push_back(eval::LoadDetectorFrames(context, a->o.net.input_size_px));
        ids.push_back(s.name);
        bar.Update(++done, static_cast<int>(split.train.size()));
      }
      bar.Finish();
    }
    for (const auto& s : split.validation)
      val_ids.push_back(s.name);
    const double load_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    learning::SetThreads(a->o.threads);
    learning::DetectorNet net =
        start ? std::move(*start) : learning::DetectorNet(a->o.net, a->o.seed);
    const learning::DetectorTrainResult r = TrainInterruptibly(
        a->arch, a->quiet, [&](const TrainProgressFn& progress, const std::atomic<bool>* cancel) {
          return learning::TrainDetector(net, data, a->o, a->out, a->resume, progress, cancel);
        });

    // Validation on the held-out sequences, against their labels and (simulated) the truth: the
    // mean over sequences of each sequence's average precision.
    nlohmann::json metrics = nlohmann::json::object();
    if (!r.cancelled && !split.validation.empty()) {
      ProgressBar vbar("validating", a->quiet);
      double ms = 0.0, ap_t = 0.0, ap_v = 0.0, iou = 0.0;
      int frames = 0, n_t = 0, n_v = 0, done = 0;
      for (const auto& s : split.validation) {
        const eval::SequenceContext context = Open(s.dir);
        const eval::DetectionStats st = eval::RunDetector(context, net, "validation", false);
        ms += st.ms_per_frame * st.frames;
        frames += st.frames;
        if (st.ap_vs_thermal) ap_t += *st.ap_vs_thermal, ++n_t;
        if (st.ap_vs_truth) ap_v += *st.ap_vs_truth, iou += *st.iou_vs_truth, ++n_v;
        vbar.Update(++done, static_cast<int>(split.validation.size()));
      }
      vbar.Finish();
      auto mean = [](double sum, int n) {
        return n ? nlohmann::json(sum / n) : nlohmann::json(nullptr);
      };
      metrics = {{"sequences", val_ids},
                 {"frames", frames},
                 {"ms_per_frame", frames > 0 ? ms / frames : 0.0},
                 {"ap_vs_thermal", mean(ap_t, n_t)},
                 {"ap_vs_truth", mean(ap_v, n_v)},
                 {"iou_vs_truth", mean(iou, n_v)}};
    }
    const nlohmann::json info = {
        {"name", fs::path(a->out).filename().string()},
        {"software_version", DECANT_VERSION},
        {"dataset",
         {{"path", fs::absolute(a->dataset).string()},
          {"sequences", ids},
          {"data_hash", learning::DetectorDataHash(data)}}},
        {"labels", "effective labels: corrected where a person corrected, else thermal"},
        {"training", training},
        {"iterations", r.iterations},
        {"seconds", r.seconds},
        {"seconds_per_iteration", r.seconds_per_iteration},
        {"final_loss", r.loss.empty() ? 0.0 : r.loss.back()},
        {"threads", a->o.threads},
        {"validation", metrics}};
    if (!r.cancelled) net.Save(a->out, info);
    Output out;
    out.json = TrainResultJson(r, a->out, load_s);
    out.json["arch"] = a->arch;
    out.json["train_sequences"] = ids.size();
    out.json["validation_sequences"] = val_ids.size();
    out.json["weights_hash"] = net.WeightsHash();
    out.json["validation"] = metrics;
    out.text = TrainResultText(r, a->arch, a->out);
    return out;
  });
}

// The sequences' detections by `detector` and their ground truth, made where missing (the volume
// networks train on both).
void PrepareVolumeInputs(const std::vector<dataset::SequenceSummary>& sequences,
                         const fs::path& detector_dir, const std::string& detector_name,
                         bool quiet) {
  std::optional<learning::DetectorNet> detector;
  ProgressBar bar("detections and ground truth", quiet);
  int done = 0;
  for (const auto& s : sequences) {
    eval::SequenceContext context = Open(s.dir);
    if (!fs::is_regular_file(dataset::GroundTruthPath(s.dir))) eval::ComputeGroundTruth(context);
    if (!dataset::HasDetections(s.dir, detector_name)) {
      if (!detector) detector.emplace(learning::DetectorNet::Load(detector_dir));
      eval::RunDetector(context, *detector, detector_name, true);
    }
    bar.Update(++done, static_cast<int>(sequences.size()));
  }
  bar.Finish();
}

void AddTrainVolume(CLI::App* train) {
  CLI::App* cmd = train->add_subcommand(
      "volume", "Train a model-free volume network on a dataset's detections and ground truth");
  struct Args {
    std::string dataset, out, arch = "mf", inputs = "det", detector = "detector-lstm-ft",
                              tower_from, init_from;
    learning::VolumeTrainOptions o;
    double val_fraction = 0.25;
    bool resume = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATASET", a->dataset, "A folder of sequences")->required();
  cmd->add_option("--arch", a->arch, "cnn, mf (the paper's choice) or lstm")
      ->check(CLI::IsMember({"cnn", "mf", "lstm"}))
      ->capture_default_str();
  cmd->add_option("--inputs", a->inputs, "det (detections alone), det+rgb or det+depth")
      ->check(CLI::IsMember({"det", "det+rgb", "det+depth", "rgb", "depth"}))
      ->capture_default_str();
  cmd->add_option("--detector", a->detector,
                  "The colour detector whose detections the network reads (shipped name or "
                  "directory); run over sequences that lack them")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "The model directory to write")->required();
  cmd->add_option("--iterations", a->o.iterations, "Iterations in all, pre-training included")
      ->capture_default_str();
  cmd->add_option("--seed", a->o.seed, "Seeds the weights, the split and the sampling");
  cmd->add_flag("--resume", a->resume, "Continue from the checkpoint in --out");
  cmd->add_option("--val-fraction", a->val_fraction,
                  "Sequences held out: the network's P(v | v~) is counted on them")
      ->check(CLI::Range(0.0, 0.9))
      ->capture_default_str();
  cmd->add_option("--input-size", a->o.net.input_size_px, "Crop side, px (x8; the paper's 160)")
      ->capture_default_str();
  cmd->add_option("--window", a->o.net.window, "Multi-frame window (the paper's 32)")
      ->capture_default_str();
  cmd->add_option("--window-stride", a->o.net.window_stride,
                  "Frames between the window's members (1: consecutive)")
      ->capture_default_str();
  cmd->add_option("--batch", a->o.batch,
                  "Per iteration (0: the paper's 32 frames, 5 windows/clips)");
  cmd->add_option("--unroll", a->o.unroll, "LSTM clip length (the paper's 32)");
  cmd->add_option("--learning-rate", a->o.learning_rate, "Adam's (the paper's 1e-4)");
  cmd->add_option("--pretrain-fraction", a->o.pretrain_fraction,
                  "Share of iterations on the frames where the volume changes");
  cmd->add_flag("!--no-augment", a->o.augment, "No mirroring (or colour jitter)");
  cmd->add_option("--label-sigma", a->o.label_sigma_classes,
                  "Softmax loss against a Gaussian of this many classes around the volume's "
                  "(0: the paper's one class)");
  cmd->add_option("--tower-from", a->tower_from,
                  "Start the convolutions from this trained volume network's (same inputs and "
                  "size)");
  cmd->add_option("--init-from", a->init_from,
                  "Start from a trained volume network's weights (a shipped name or a directory) "
                  "of the same variant, size and window: fine-tuning, for instance on another "
                  "detector's detections");
  cmd->add_option("--checkpoint-every-s", a->o.checkpoint_every_s, "Seconds between checkpoints");
  cmd->add_option("--threads", a->o.threads, "libtorch threads (0: all cores)");
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  Bind(cmd, [a]() {
    a->o.net.arch = learning::VolumeArchFromString(a->arch);
    a->o.net.inputs = learning::VolumeInputsFromString(a->inputs);
    a->o.Validate();
    RequireCheckpoint(a->resume, a->out);
    if (!a->tower_from.empty() && !a->init_from.empty())
      throw InputError("--tower-from and --init-from: give one (--init-from starts every layer)");
    nlohmann::json training = a->o.ToJson();
    // On --resume, the checkpoint's weights replace these.
    std::optional<learning::VolumeNet> start = InitFrom<learning::VolumeNet>(
        a->init_from, a->o.net,
        [](const learning::VolumeNetConfig& c, const learning::VolumeNetConfig& w) {
          return c.ToJson() == w.ToJson();
        },
        [](const learning::VolumeNetConfig& c) {
          return c.Name() + " of " + std::to_string(c.input_size_px) + " px (window " +
                 std::to_string(c.window) + ", stride " + std::to_string(c.window_stride) + ", " +
                 std::to_string(c.classes) + " classes)";
        },
        &training);
    const auto t0 = std::chrono::steady_clock::now();
    const Split split = SplitDataset(a->dataset, a->val_fraction, a->o.seed);
    const fs::path detector_dir = learning::ResolveModel(a->detector, ModelsDir());
    const std::string detector_name = fs::absolute(detector_dir).lexically_normal().filename();
    std::vector<dataset::SequenceSummary> everything = split.train;
    everything.insert(everything.end(), split.validation.begin(), split.validation.end());
    learning::SetThreads(a->o.threads);
    PrepareVolumeInputs(everything, detector_dir, detector_name, a->quiet);
    auto load = [&](const std::vector<dataset::SequenceSummary>& which, const char* what) {
      std::vector<learning::VolumeSequence> data;
      ProgressBar bar(what, a->quiet);
      int done = 0;
      for (const auto& s : which) {
        data.push_back(eval::LoadVolumeFrames(Open(s.dir), detector_name, a->o.net));
        bar.Update(++done, static_cast<int>(which.size()));
      }
      bar.Finish();
      return data;
    };
    const std::vector<learning::VolumeSequence> data = load(split.train, "loading");
    const std::vector<learning::VolumeSequence> validation =
        load(split.validation, "loading validation");
    const double load_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    learning::VolumeNet net = start ? std::move(*start) : learning::VolumeNet(a->o.net, a->o.seed);
    if (!a->tower_from.empty() && !a->resume)
      net.CopyTowerFrom(
          learning::VolumeNet::Load(learning::ResolveModel(a->tower_from, ModelsDir())));
    const learning::DetectorTrainResult r = TrainInterruptibly(
        a->o.net.Name(), a->quiet,
        [&](const TrainProgressFn& progress, const std::atomic<bool>* cancel) {
          return learning::TrainVolume(net, data, a->o, a->out, a->resume, progress, cancel);
        });

    // P(v | v~) from the held-out sequences (the training ones would make the network look
    // surer than it is), or from the training ones when nothing was held out.
    nlohmann::json metrics = nlohmann::json::object();
    if (!r.cancelled) {
      ProgressBar vbar("counting P(v | v~)", a->quiet);
      const auto& counted = validation.empty() ? data : validation;
      const learning::VolumeRun run = learning::RunVolumeNet(
          net, counted, [&](int done, int total) { vbar.Update(done, total); });
      vbar.Finish();
      net.SetConfusion(run.confusion);
      metrics = {{"sequences", validation.empty() ? "train" : "validation"},
                 {"frames", std::accumulate(counted.begin(), counted.end(), 0,
                                            [](int n, const learning::VolumeSequence& s) {
                                              return n + static_cast<int>(s.input.size());
                                            })},
                 {"rmse_expected_ml", run.rmse_ml},
                 {"ms_per_frame", run.ms_per_frame}};
    }
    nlohmann::json ids = nlohmann::json::array(), val_ids = nlohmann::json::array();
    for (const auto& s : split.train)
      ids.push_back(s.name);
    for (const auto& s : split.validation)
      val_ids.push_back(s.name);
    const nlohmann::json info = {
        {"name", fs::path(a->out).filename().string()},
        {"software_version", DECANT_VERSION},
        {"dataset",
         {{"path", fs::absolute(a->dataset).string()},
          {"sequences", ids},
          {"validation_sequences", val_ids},
          {"data_hash", learning::VolumeDataHash(data)}}},
        {"detector", detector_name},
        {"targets", "groundtruth.csv (the paper's Viterbi ground truth), never the simulator's"},
        {"training", training},
        {"tower_from",
         a->tower_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(a->tower_from)},
        {"iterations", r.iterations},
        {"seconds", r.seconds},
        {"seconds_per_iteration", r.seconds_per_iteration},
        {"final_loss", r.loss.empty() ? 0.0 : r.loss.back()},
        {"threads", a->o.threads},
        {"validation", metrics}};
    if (!r.cancelled) net.Save(a->out, info);
    Output out;
    out.json = TrainResultJson(r, a->out, load_s);
    out.json["variant"] = a->o.net.Name();
    out.json["train_sequences"] = ids.size();
    out.json["validation_sequences"] = val_ids.size();
    out.json["parameters"] = net.parameter_count();
    out.json["weights_hash"] = net.WeightsHash();
    out.json["validation"] = metrics;
    out.text = TrainResultText(r, a->o.net.Name(), a->out);
    return out;
  });
}

void AddDetect(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("detect", "Run a colour detector over a sequence; writes detections/");
  struct Args {
    std::string seq, model;
    int threads = 0;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("SEQ", a->seq, "Sequence directory")->required();
  cmd->add_option("--model", a->model, "A shipped model's name or a model directory")->required();
  cmd->add_option("--threads", a->threads,
                  "libtorch threads (0: all cores; 1 when running one detect per core, as two "
                  "processes of two threads each on two cores run many times slower)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  Bind(cmd, [a]() {
    const fs::path dir = learning::ResolveModel(a->model, ModelsDir());
    learning::SetThreads(a->threads);
    learning::DetectorNet net = learning::DetectorNet::Load(dir);
    const eval::SequenceContext context = Open(a->seq);
    ProgressBar bar("detect", a->quiet);
    const std::string name = dir.filename().string();
    const eval::DetectionStats st =
        eval::RunDetector(context, net, name, true, {}, [&](int d, int n) { bar.Update(d, n); });
    bar.Finish();
    Output out;
    out.json = StatsJson(st);
    out.json["model"] = name;
    out.json["detections"] = st.dir.string();
    std::ostringstream text;
    text << st.frames << " frames, " << st.ms_per_frame << " ms a frame; written to "
         << st.dir.string() << "\n";
    if (st.ap_vs_truth) text << "AP against the true masks " << *st.ap_vs_truth << "\n";
    out.text = text.str();
    return out;
  });
}

void AddModels(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("models", "List the shipped trained models");
  Bind(cmd, []() {
    Output out;
    nlohmann::json list = nlohmann::json::array();
    std::ostringstream text;
    const fs::path root = ModelsDir();
    std::vector<fs::path> dirs;
    if (fs::is_directory(root))
      for (const auto& e : fs::directory_iterator(root))
        if (e.is_directory() && fs::exists(e.path() / "model.json")) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& d : dirs) {
      std::ifstream in(d / "model.json");
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception& e) {
        list.push_back({{"name", d.filename().string()}, {"error", e.what()}});
        continue;
      }
      std::uintmax_t bytes = 0;
      for (const auto& f : fs::directory_iterator(d))
        if (f.is_regular_file()) bytes += f.file_size();
      list.push_back({{"name", d.filename().string()},
                      {"kind", j.value("kind", "")},
                      {"arch", j.value("arch", "")},
                      {"input_size_px", j.value("input_size_px", 0)},
                      {"iterations", j.value("iterations", 0)},
                      {"seconds", j.value("seconds", 0.0)},
                      {"bytes", bytes},
                      {"validation", j.value("validation", nlohmann::json::object())}});
      text << d.filename().string() << "  " << j.value("kind", "") << " " << j.value("arch", "")
           << "  " << j.value("iterations", 0) << " iterations\n";
    }
    out.json = {{"models_dir", root.string()}, {"models", list}};
    out.text = list.empty() ? "no models in " + root.string() + "\n" : text.str();
    return out;
  });
}

}  // namespace

nlohmann::json EvaluateDetectors(const std::vector<fs::path>& sequences,
                                 const std::vector<std::string>& detectors, const fs::path& out) {
  learning::SetThreads(0);
  struct Curves {
    eval::PrecisionRecall vs_thermal, vs_truth;
    double ms = 0.0;
    int frames = 0;
  };
  std::vector<std::string> names;
  std::vector<learning::DetectorNet> nets;
  for (const std::string& d : detectors) {
    const fs::path dir = learning::ResolveModel(d, ModelsDir());
    nets.push_back(learning::DetectorNet::Load(dir));
    names.push_back(dir.filename().string());
  }
  std::vector<Curves> curves(nets.size());
  eval::PrecisionRecall thermal;
  bool simulated = false;
  ProgressBar bar("detectors");
  int done = 0;
  for (const fs::path& seq : sequences) {
    const eval::SequenceContext context = Open(seq);
    if (!context.has_labels())
      throw InputError("sequence '" + seq.string() + "': no labels (run `decant-cli label` first)");
    for (std::size_t k = 0; k < nets.size(); ++k) {
      const eval::DetectionStats st = eval::RunDetector(context, nets[k], names[k], false);
      curves[k].vs_thermal.Merge(st.vs_thermal);
      curves[k].vs_truth.Merge(st.vs_truth);
      curves[k].ms += st.ms_per_frame * st.frames;
      curves[k].frames += st.frames;
    }
    if (context.reader().has_truth()) {
      simulated = true;
      thermal.Merge(eval::ThermalAgainstTruth(context));
    }
    bar.Update(++done, static_cast<int>(sequences.size()));
  }
  bar.Finish();
  auto curve_json = [](const eval::PrecisionRecall& pr) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& p : pr.Curve())
      points.push_back({p.threshold, p.precision, p.recall});
    return nlohmann::json{
        {"ap", OptionalJson(pr.AveragePrecision())},
        {"iou_at_0.5", pr.positives() > 0 ? nlohmann::json(pr.IoU(0.5)) : nlohmann::json(nullptr)},
        {"curve_threshold_precision_recall", points}};
  };
  nlohmann::json j = nlohmann::json::object();
  std::vector<std::pair<std::string, const eval::PrecisionRecall*>> vs_thermal, vs_truth;
  for (std::size_t k = 0; k < nets.size(); ++k) {
    j[names[k]] = {
        {"vs_thermal", curve_json(curves[k].vs_thermal)},
        {"vs_truth", simulated ? curve_json(curves[k].vs_truth) : nlohmann::json(nullptr)},
        {"ms_per_frame", curves[k].frames ? curves[k].ms / curves[k].frames : 0.0},
        {"frames", curves[k].frames}};
    vs_thermal.emplace_back(names[k], &curves[k].vs_thermal);
    vs_truth.emplace_back(names[k], &curves[k].vs_truth);
  }
  if (simulated) {
    j["thermal"] = {{"vs_truth", curve_json(thermal)}};
    vs_truth.emplace_back("thermal labels", &thermal);
  }
  eval::WritePrecisionRecallPlot(
      out / "pr.png", simulated ? "against the true masks" : "against the thermal labels",
      simulated ? vs_truth : vs_thermal);
  if (simulated)
    eval::WritePrecisionRecallPlot(out / "pr_vs_thermal.png", "against the thermal labels",
                                   vs_thermal);
  dataset::WriteFileAtomically(out / "pr.json", j.dump(2) + "\n");
  return j;
}

void AddLearningCommands(CLI::App& app) {
  CLI::App* train = app.add_subcommand("train", "Train a network");
  train->require_subcommand(1);
  AddTrainDetector(train);
  AddTrainVolume(train);
  AddDetect(app);
  AddModels(app);
}

}  // namespace decant::cli
