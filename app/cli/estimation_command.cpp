#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "decant/base/error.h"
#include "decant/base/number_format.h"
#include "decant/base/resources.h"
#include "decant/dataset/derived_files.h"
#include "decant/engine/engine.h"
#include "decant/estimation/estimator.h"
#include "decant/estimation/outflow.h"
#include "decant/eval/pipeline.h"
#include "decant/eval/volume.h"
#include "decant/learning/network_detector.h"
#include "decant/learning/volume_net.h"
#include "decant/sensors/image_file.h"
#include "decant/sensors/regions.h"
#include "decant/stages/stages.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace decant::cli {
namespace {

namespace fs = std::filesystem;

// The recording's producer (what made it: for an engine's pour, its estimator's settings), or an
// empty object where there is no readable meta.json (Open then says what is wrong with it).
nlohmann::json RecordedProducer(const std::string& seq) {
  std::ifstream in(fs::path(seq) / "meta.json");
  const nlohmann::json meta = nlohmann::json::parse(in, nullptr, false);
  if (meta.is_discarded() || !meta.is_object() || !meta.contains("producer") ||
      !meta["producer"].is_object())
    return nlohmann::json::object();
  return meta["producer"];
}

eval::SequenceContext Open(const std::string& seq) {
  const dataset::SequenceReader probe(seq);
  return eval::SequenceContext(seq, eval::SequenceContainer(probe, FindResourceDir()));
}

void AddGroundTruth(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "groundtruth",
      "The paper's offline ground truth: thermal labels, model-based, Viterbi, scale");
  auto seq = std::make_shared<std::string>();
  cmd->add_option("SEQ", *seq, "Sequence directory")->required();
  Bind(cmd, [seq]() {
    eval::SequenceContext context = Open(*seq);
    const eval::GroundTruth gt = eval::ComputeGroundTruth(context);
    Output out;
    out.json = {{"frames", gt.volume_ml.size()},
                {"rmse_vs_truth_ml", OptionalJson(gt.rmse_vs_truth_ml)},
                {"scale_readings", gt.scale_readings},
                {"slope", gt.slope},
                {"intercept_ml", gt.intercept},
                {"final_ml", gt.volume_ml.empty() ? 0.0 : gt.volume_ml.back()}};
    std::ostringstream text;
    text << "ground truth for " << gt.volume_ml.size() << " frames written to " << *seq
         << "/groundtruth.csv";
    if (gt.rmse_vs_truth_ml)
      text << "; RMSE against the simulator's truth " << *gt.rmse_vs_truth_ml << " ml";
    text << "\n";
    out.text = text.str();
    return out;
  });
}

// The shipped volume networks, in the paper's order (single-frame, multi-frame, LSTM; detections,
// with colour, with depth), those that are there, and the default network beside the variant it
// is where that is not its name (mf-det-ft4 after mf-det).
std::vector<std::string> ShippedVolumeModels() {
  const fs::path models = FindResourceDir() / "models";
  const std::string default_model = stages::DefaultVolumeModel();
  const std::string default_variant =
      fs::is_regular_file(models / default_model / "model.json")
          ? learning::VolumeNetConfig::Read(models / default_model).Name()
          : "";
  std::vector<std::string> names;
  for (const char* arch : {"cnn", "mf", "lstm"})
    for (const char* inputs : {"det", "rgb", "depth"}) {
      const std::string name = std::string(arch) + "-" + inputs;
      if (fs::is_regular_file(models / name / "model.json")) names.push_back(name);
      if (name == default_variant && name != default_model) names.push_back(default_model);
    }
  return names;
}

// An estimator by the CLI's names: `method` is model-based-thermal, model-based-detector,
// model-free, or a volume network's name ("mf-det", ...: model-free with that network); `model`
// the method's network (model-free's volume network, model-based-detector's detector);
// `detector_model` the detector under model-free. Shipped names or directories.
eval::EstimatorOptions NetworkEstimator(const std::string& method, const std::string& model,
                                        const std::string& detector_model) {
  using estimation::EstimatorKind;
  eval::EstimatorOptions o;
  const fs::path models = FindResourceDir() / "models";
  const auto names = estimation::EstimatorKindNames();
  // A volume network's name is model-free with that network.
  o.kind = std::find(names.begin(), names.end(), method) != names.end()
               ? estimation::EstimatorKindFromString(method)
               : EstimatorKind::kModelFree;
  if (o.kind == EstimatorKind::kModelBasedThermal) return o;
  const std::string default_detector =
      stages::DefaultDetectorModel(perception::DetectorKind::kLstm);
  if (o.kind == EstimatorKind::kModelBasedDetector) {
    // Its one network is the detector: --model or --detector-model name it alike (the second was
    // once ignored here, silently).
    if (!model.empty() && !detector_model.empty() && model != detector_model)
      throw InputError("--method " + method + " reads one detector: --model '" + model +
                       "' and --detector-model '" + detector_model + "' name two");
    const std::string& detector = !model.empty() ? model : detector_model;
    o.detector_model =
        learning::ResolveModel(detector.empty() ? default_detector : detector, models);
    return o;
  }
  const std::string volume = method != ToString(EstimatorKind::kModelFree) ? method
                             : model.empty() ? stages::DefaultVolumeModel()
                                             : model;
  o.volume_model = learning::ResolveModel(volume, models);
  // The detector the network was trained on, unless another is asked for.
  const fs::path trained = learning::TrainedDetector(o.volume_model, models);
  o.detector_model = !detector_model.empty() ? learning::ResolveModel(detector_model, models)
                     : !trained.empty()      ? trained
                                             : learning::ResolveModel(default_detector, models);
  return o;
}

// One frame's evidence, over its RGB image dimmed: the pixels the best bin expects liquid at,
// green where labelled and blue where not; labels it does not expect, red (they speak for a
// higher bin); and, when the truth is known, the true bin's expected liquid outlined in yellow.
void WriteExplanation(const fs::path& png, const cv::Mat& rgb, const cv::Mat& labels,
                      const estimation::ModelBasedObserver& observer, int best,
                      std::optional<int> truth_bin) {
  cv::Mat out = rgb * 0.5;
  const cv::Mat expected = observer.ExpectedMask(best);
  const cv::Mat labelled = labels > 0;
  out.setTo(cv::Scalar(0, 200, 0), expected & labelled);
  out.setTo(cv::Scalar(255, 80, 0), expected & ~labelled);
  out.setTo(cv::Scalar(0, 0, 255), ~expected & labelled);
  if (truth_bin) {
    std::vector<std::vector<cv::Point>> outline;
    cv::findContours(observer.ExpectedMask(*truth_bin), outline, cv::RETR_EXTERNAL,
                     cv::CHAIN_APPROX_NONE);
    cv::drawContours(out, outline, -1, cv::Scalar(0, 255, 255), 1);
  }
  sensors::WriteImage(png, out);
}

void AddEstimate(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("estimate", "Run an online volume estimator over a recorded sequence");
  struct Args {
    std::string seq, method = estimation::ToString(estimation::EstimatorKind::kModelBasedThermal),
                     transition, model, detector_model, outflow;
    OutflowFilterChoice filter;
    int explain = -1;
    std::string explain_image;
    std::optional<int> bins;
    double max_ml = 400.0;
    ObservationChoice observation;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("SEQ", a->seq, "Sequence directory")->required();
  cmd->add_option("--method", a->method, "Estimator")
      ->check(CLI::IsMember(estimation::EstimatorKindNames()))
      ->capture_default_str();
  cmd->add_option("--model", a->model,
                  "The estimator's network, a shipped name or a directory: model-free's volume "
                  "network (default " +
                      stages::DefaultVolumeModel() +
                      ", the paper's choice), model-based-detector's detector");
  cmd->add_option("--detector-model", a->detector_model,
                  "The colour detector under model-free (default: the one the volume network was "
                  "trained on), or model-based-detector's detector (as --model; default "
                  "detector-lstm-ft)");
  cmd->add_option("--transition", a->transition, "A learned transition model (JSON)");
  cmd->add_option("--outflow", a->outflow,
                  "The source's outflow prior (decant-cli train-outflow), with the recording's "
                  "initial volume, or none; colour estimators only (default: model-free replays "
                  "a recorded model-free pour with the prior it ran with, with its weight, scale "
                  "and bins; otherwise none)");
  AddOutflowFilterOptions(cmd, &a->filter);
  cmd->add_option("--bins", a->bins,
                  "Histogram bins over [0, --max-ml] (default: 20; 100 with --outflow, as a pour)");
  cmd->add_option("--max-ml", a->max_ml, "Top of the histogram, ml")->capture_default_str();
  auto* explain = cmd->add_option("--explain-frame", a->explain,
                                  "Also report that frame's log-likelihood per bin");
  cmd->add_option("--explain-image", a->explain_image,
                  "With --explain-frame: draw which pixels speak for which bin (PNG)")
      ->needs(explain);
  AddObservationOptions(cmd, &a->observation);
  Bind(cmd, [a]() {
    const estimation::ObservationTable table = a->observation.Resolve();
    eval::EstimatorOptions o = NetworkEstimator(a->method, a->model, a->detector_model);
    o.table = table;
    if (!a->transition.empty()) o.transition = a->transition;
    // A model-free replay of a model-free pour runs, unless told otherwise, with the prior and
    // filter the pour ran with (its producer's), so that it reads the recording as the pour did.
    std::optional<int> bins = a->bins;
    OutflowFilterChoice filter = a->filter;
    if (a->outflow.empty() && o.kind == estimation::EstimatorKind::kModelFree) {
      const nlohmann::json producer = RecordedProducer(a->seq);
      const std::string recorded = producer.value("outflow", "");
      if (producer.value("estimator", "") == "model-free" && !recorded.empty()) {
        o.outflow = recorded;
        if (!filter.weight)
          filter.weight = producer.value("outflow_weight", estimation::kDefaultOutflowWeight);
        if (!filter.likelihood_scale)
          filter.likelihood_scale = producer.value("likelihood_scale", 1.0);
        if (!bins) bins = producer.value("bins", engine::DefaultBins(o.outflow));
      }
    } else if (a->outflow != "none") {
      o.outflow = a->outflow;
    }
    o.bins = estimation::VolumeBins{0.0, a->max_ml, bins.value_or(engine::DefaultBins(o.outflow))};
    o.outflow_weight = filter.Weight();
    o.likelihood_scale = filter.LikelihoodScale(o.outflow);
    o.Validate();  // before the sequence is read and located
    eval::SequenceContext context = Open(a->seq);
    if (!o.outflow.empty() && !(context.reader().meta().initial_volume_ml > 0.0))
      throw InputError("estimate: the outflow prior needs the volume in the source at the start; " +
                       a->seq + "'s meta.json gives no initial_volume_ml");
    nlohmann::json explained;
    if (a->explain >= 0) {
      if (!context.located().ok()) throw InputError("estimate: " + context.located().message);
      const estimation::VolumeBins bins;
      if (!context.has_labels()) context.WriteThermalLabels();
      const eval::SequenceObserver labels_observer(context, bins, table);
      const estimation::ModelBasedObserver& observer = labels_observer.For(a->explain);
      const cv::Mat labels = context.Labels(a->explain);
      const auto ll = observer.LogLikelihood(labels);
      const double top = *std::max_element(ll.begin(), ll.end());
      for (int b = 0; b < bins.count; ++b) {
        explained.push_back(
            {{"bin_centre_ml", bins.centre_ml(b)},
             {"log_likelihood", ll[b] - top},
             {"expected_liquid_pixels", cv::countNonZero(observer.ExpectedMask(b))}});
      }
      explained = {
          {"frame", a->explain},
          {"labelled_liquid_pixels",
           cv::countNonZero(labels & (context.located().regions == sensors::kRegionInner))},
          {"bins", explained}};
      if (!a->explain_image.empty()) {
        const int best = static_cast<int>(std::max_element(ll.begin(), ll.end()) - ll.begin());
        const sensors::Frame frame = context.reader().ReadFrame(a->explain, dataset::kRgb);
        std::optional<int> truth_bin;
        if (frame.truth) truth_bin = bins.BinOf(frame.truth->target_ml);
        WriteExplanation(a->explain_image, frame.rgb, labels, observer, best, truth_bin);
        explained["best_bin_centre_ml"] = bins.centre_ml(best);
        if (truth_bin) explained["truth_bin_centre_ml"] = bins.centre_ml(*truth_bin);
        explained["image"] = a->explain_image;
      }
    }
    const eval::EstimateSeries s = eval::RunEstimator(context, o);
    Output out;
    out.json = {{"frames", s.median_ml.size()},
                {"rmse_ml", OptionalJson(s.rmse_ml)},
                {"mae_ml", OptionalJson(s.mae_ml)},
                {"final_error_ml", OptionalJson(s.final_error_ml)},
                {"rmse_vs_truth_ml", OptionalJson(s.rmse_vs_truth_ml)},
                {"final_error_vs_truth_ml", OptionalJson(s.final_error_vs_truth_ml)},
                {"skipped_frames", s.skipped_frames},
                {"estimates", dataset::EstimatesPath(a->seq, eval::EstimateName(o)).string()}};
    if (!o.volume_model.empty()) out.json["model"] = o.volume_model.filename().string();
    out.json["outflow"] = o.outflow.string();  // empty: none
    out.json["bins"] = o.bins.count;
    out.json["likelihood_scale"] = o.likelihood_scale;
    if (!o.detector_model.empty()) out.json["detector_model"] = o.detector_model.string();
    if (!explained.is_null()) out.json["explain"] = explained;
    std::ostringstream text;
    text << eval::EstimateName(o) << " over " << s.median_ml.size() << " frames";
    if (s.rmse_ml) text << ": RMSE " << *s.rmse_ml << " ml against the ground truth";
    if (s.rmse_vs_truth_ml)
      text << ", " << *s.rmse_vs_truth_ml << " ml against the simulator's truth";
    text << "\n";
    out.text = text.str();
    return out;
  });
}

void AddEvaluate(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "evaluate", "Ground truth and estimators over a dataset: tables and plots");
  struct Args {
    std::string dataset, out,
        methods = estimation::ToString(estimation::EstimatorKind::kModelBasedThermal), detectors,
        detector_model;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATASET", a->dataset, "A folder of sequences (as `sim dataset` writes)")
      ->required();
  cmd->add_option("--methods", a->methods,
                  "Comma-separated estimators (model-based-thermal, model-based-detector, "
                  "model-free, or a volume network's name such as mf-det), all (the two "
                  "model-based, every shipped variant and the default network), or none")
      ->capture_default_str();
  cmd->add_option("--detector-model", a->detector_model,
                  "The colour detector under model-based-detector (default " +
                      stages::DefaultDetectorModel(perception::DetectorKind::kLstm) +
                      ") and the volume networks (default: the one each was trained on)");
  cmd->add_option("--detectors", a->detectors,
                  "Comma-separated colour detectors (shipped names or model directories): "
                  "precision-recall curves, pr.png and pr.json");
  cmd->add_option("--out", a->out, "Folder for the table and the plots")->required();
  Bind(cmd, [a]() {
    auto split = [](const std::string& list) {
      std::vector<std::string> items;
      std::stringstream ss(list);
      for (std::string m; std::getline(ss, m, ',');)
        if (!m.empty() && m != "none") items.push_back(m);
      return items;
    };
    std::vector<std::string> methods;
    for (const std::string& m : split(a->methods)) {
      if (m != "all") {
        methods.push_back(m);
        continue;
      }
      methods.push_back(ToString(estimation::EstimatorKind::kModelBasedThermal));
      methods.push_back(ToString(estimation::EstimatorKind::kModelBasedDetector));
      for (const std::string& v : ShippedVolumeModels())
        methods.push_back(v);
    }
    const std::vector<std::string> detectors = split(a->detectors);
    if (!fs::is_directory(a->dataset))
      throw InputError("dataset '" + a->dataset + "': not a directory");
    std::vector<fs::path> sequences;
    for (const auto& e : fs::directory_iterator(a->dataset)) {
      if (e.is_directory() && fs::exists(e.path() / "meta.json")) sequences.push_back(e.path());
    }
    std::sort(sequences.begin(), sequences.end());
    if (sequences.empty())
      throw InputError("dataset '" + a->dataset + "': no sequences (folders with meta.json)");
    fs::create_directories(a->out);
    nlohmann::json detectors_json = nlohmann::json(nullptr);
    if (!detectors.empty()) detectors_json = EvaluateDetectors(sequences, detectors, a->out);
    if (methods.empty()) {
      Output out;
      out.json = {{"detectors", detectors_json}, {"out", a->out}};
      dataset::WriteFileAtomically(fs::path(a->out) / "evaluation.json", out.json.dump(2) + "\n");
      return out;
    }
    struct Acc {
      double sq = 0, abs = 0, sq_truth = 0;
      int n = 0, n_truth = 0, sequences = 0;
    };
    std::map<std::string, std::map<std::string, Acc>> table;  // method -> container -> errors
    std::map<std::string, Acc> gt_table;
    std::set<std::string> plotted;
    nlohmann::json per_sequence = nlohmann::json::array();
    ProgressBar bar("evaluating");
    int done = 0;
    // Ground truth for every sequence first, corrected per container across them, then the
    // estimators against it.
    std::vector<std::unique_ptr<eval::SequenceContext>> contexts;
    std::vector<eval::GroundTruth> gts;
    for (const auto& seq : sequences) {
      contexts.push_back(std::make_unique<eval::SequenceContext>(Open(seq.string())));
      gts.push_back(eval::ComputeGroundTruth(*contexts.back()));
    }
    std::vector<std::pair<const eval::SequenceContext*, eval::GroundTruth*>> items;
    for (std::size_t i = 0; i < contexts.size(); ++i)
      items.emplace_back(contexts[i].get(), &gts[i]);
    eval::CorrectPerContainer(items);
    for (std::size_t k = 0; k < sequences.size(); ++k) {
      const auto& seq = sequences[k];
      eval::SequenceContext& context = *contexts[k];
      const std::string container = context.reader().meta().container_id;
      const eval::GroundTruth& gt = gts[k];
      nlohmann::json row = {{"sequence", seq.filename().string()},
                            {"container", container},
                            {"groundtruth_rmse_vs_truth_ml", OptionalJson(gt.rmse_vs_truth_ml)}};
      if (gt.rmse_vs_truth_ml) {
        gt_table[container].sq_truth += *gt.rmse_vs_truth_ml * *gt.rmse_vs_truth_ml;
        ++gt_table[container].n_truth;
      }
      std::vector<eval::PlotSeries> series{
          {"ground truth (Viterbi, scale)", gt.volume_ml, {0, 0, 0}}};
      if (context.reader().has_truth()) {
        std::vector<double> truth;
        for (const auto& r : context.reader().records())
          truth.push_back(r.truth->target_ml);
        series.push_back({"simulator's truth", truth, {0, 160, 0}});
      }
      std::vector<double> times;
      std::size_t others = 0;  // methods plotted with no colour of their own
      for (const auto& m : methods) {
        const eval::EstimatorOptions o = NetworkEstimator(
            m,
            m == ToString(estimation::EstimatorKind::kModelBasedDetector) ? a->detector_model : "",
            a->detector_model);
        const eval::EstimateSeries s = eval::RunEstimator(context, o);
        times = s.time_s;
        Acc& acc = table[m][container];
        const double n = static_cast<double>(s.median_ml.size());
        if (s.rmse_ml) {
          acc.sq += *s.rmse_ml * *s.rmse_ml * n;
          acc.abs += *s.mae_ml * n;
          acc.n += static_cast<int>(n);
        }
        if (s.rmse_vs_truth_ml) {
          acc.sq_truth += *s.rmse_vs_truth_ml * *s.rmse_vs_truth_ml * n;
          acc.n_truth += static_cast<int>(n);
        }
        ++acc.sequences;
        row[m] = {{"rmse_ml", OptionalJson(s.rmse_ml)},
                  {"mae_ml", OptionalJson(s.mae_ml)},
                  {"rmse_vs_truth_ml", OptionalJson(s.rmse_vs_truth_ml)}};
        // The paper's Figure 7: the two model-based estimators and the multi-frame network on
        // detections, each in its colour (every method when there are only a few, the others
        // each in one of their own).
        static const std::map<std::string, std::array<int, 3>> kColours = {
            {ToString(estimation::EstimatorKind::kModelBasedThermal), {230, 120, 40}},
            {ToString(estimation::EstimatorKind::kModelBasedDetector), {140, 60, 140}},
            {stages::DefaultVolumeModel(), {40, 40, 210}},
            {ToString(estimation::EstimatorKind::kModelFree), {40, 40, 210}}};
        static const std::array<std::array<int, 3>, 3> kOthers = {
            {{200, 80, 0}, {0, 140, 255}, {160, 160, 0}}};
        const auto colour = kColours.find(m);
        if (colour != kColours.end())
          series.push_back({m, s.median_ml, colour->second});
        else if (methods.size() <= 3)
          series.push_back({m, s.median_ml, kOthers[others++ % kOthers.size()]});
      }
      if (!plotted.count(container) && !times.empty()) {
        eval::WriteVolumePlot(fs::path(a->out) / (container + ".png"),
                              container + " (" + seq.filename().string() + ")", times, series);
        plotted.insert(container);
      }
      per_sequence.push_back(row);
      bar.Update(++done, static_cast<int>(sequences.size()));
    }
    bar.Finish();
    nlohmann::json methods_json = nlohmann::json::object();
    std::ostringstream text;
    text << "method                 container      sequences  rmse_ml  mae_ml  rmse_vs_truth_ml\n";
    for (const auto& [m, by_container] : table) {
      Acc all;
      nlohmann::json per = nlohmann::json::object();
      for (const auto& [c, acc] : by_container) {
        per[c] = {
            {"sequences", acc.sequences},
            {"rmse_ml",
             acc.n ? nlohmann::json(std::sqrt(acc.sq / acc.n)) : nlohmann::json(nullptr)},
            {"mae_ml", acc.n ? nlohmann::json(acc.abs / acc.n) : nlohmann::json(nullptr)},
            {"rmse_vs_truth_ml", acc.n_truth ? nlohmann::json(std::sqrt(acc.sq_truth / acc.n_truth))
                                             : nlohmann::json(nullptr)}};
        char line[200];
        std::snprintf(line, sizeof line, "%-22s %-14s %9d %8.2f %7.2f %17.2f\n", m.c_str(),
                      c.c_str(), acc.sequences, acc.n ? std::sqrt(acc.sq / acc.n) : NAN,
                      acc.n ? acc.abs / acc.n : NAN,
                      acc.n_truth ? std::sqrt(acc.sq_truth / acc.n_truth) : NAN);
        text << line;
        all.sq += acc.sq;
        all.abs += acc.abs;
        all.n += acc.n;
        all.sq_truth += acc.sq_truth;
        all.n_truth += acc.n_truth;
        all.sequences += acc.sequences;
      }
      methods_json[m] = {
          {"per_container", per},
          {"overall",
           {{"sequences", all.sequences},
            {"rmse_ml",
             all.n ? nlohmann::json(std::sqrt(all.sq / all.n)) : nlohmann::json(nullptr)},
            {"mae_ml", all.n ? nlohmann::json(all.abs / all.n) : nlohmann::json(nullptr)},
            {"rmse_vs_truth_ml", all.n_truth ? nlohmann::json(std::sqrt(all.sq_truth / all.n_truth))
                                             : nlohmann::json(nullptr)}}}};
    }
    std::vector<eval::RmseBar> bars;
    for (const auto& m : methods) {
      const auto& overall = methods_json[m]["overall"];
      bars.push_back({m, overall["rmse_ml"].is_number() ? overall["rmse_ml"].get<double>() : NAN});
    }
    eval::WriteRmsePlot(
        fs::path(a->out) / "rmse.png",
        "RMSE against the ground truth, " + std::to_string(sequences.size()) + " sequences", bars);
    nlohmann::json gt_json = nlohmann::json::object();
    for (const auto& [c, acc] : gt_table) {
      gt_json[c] = {{"rmse_vs_truth_ml", std::sqrt(acc.sq_truth / acc.n_truth)},
                    {"sequences", acc.n_truth}};
    }
    Output out;
    out.json = {{"methods", methods_json},
                {"detectors", detectors_json},
                {"groundtruth", gt_json},
                {"sequences", per_sequence},
                {"out", a->out}};
    dataset::WriteFileAtomically(fs::path(a->out) / "evaluation.json", out.json.dump(2) + "\n");
    out.text = text.str() + "plots and evaluation.json in " + a->out + "\n";
    return out;
  });
}

// The sequences of a dataset folder, in name order: its training split when dataset.json names
// one (so that what is learned never saw the test pours), else every sequence in it.
std::vector<fs::path> DatasetSequences(const std::string& dataset) {
  if (!fs::is_directory(dataset)) throw InputError("dataset '" + dataset + "': not a directory");
  std::vector<fs::path> dirs;
  const fs::path index = fs::path(dataset) / "dataset.json";
  if (fs::is_regular_file(index)) {
    std::ifstream in(index);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw InputError("'" + index.string() + "': not valid JSON: " + e.what());
    }
    if (j.is_object() && j.contains("train") && j["train"].is_array()) {
      for (const auto& id : j["train"]) {
        if (!id.is_string())
          throw InputError("'" + index.string() + "': field 'train': expected names");
        const fs::path dir = fs::path(dataset) / id.get<std::string>();
        if (dir.filename() != id.get<std::string>() || !fs::exists(dir / "meta.json"))
          throw InputError("'" + index.string() + "': train sequence '" + id.get<std::string>() +
                           "' is not a sequence in " + dataset);
        dirs.push_back(dir);
      }
      std::sort(dirs.begin(), dirs.end());
      return dirs;
    }
  }
  for (const auto& e : fs::directory_iterator(dataset)) {
    if (e.is_directory() && fs::exists(e.path() / "meta.json")) dirs.push_back(e.path());
  }
  std::sort(dirs.begin(), dirs.end());
  if (dirs.empty()) throw InputError("dataset '" + dataset + "': no sequences");
  return dirs;
}

// The volume in the target per frame: "truth" (the simulator's, recorded) or "groundtruth"
// (groundtruth.csv's corrected column).
std::vector<double> ReferenceSeries(const fs::path& dir, const std::string& source) {
  std::vector<double> s;
  if (source == "truth") {
    const dataset::SequenceReader reader(dir);
    if (!reader.has_truth())
      throw InputError("'" + dir.string() + "': no simulator truth (use --from groundtruth)");
    for (const auto& r : reader.records())
      s.push_back(r.truth->target_ml);
    return s;
  }
  return dataset::ReadGroundTruthVolumes(dir);
}

void AddTrainObservation(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "train-observation",
      "Fit the model-based observation table to how the labels fall on recorded pours");
  struct Args {
    std::string dataset, out, source = "truth", detections;
    int edge_px = 1, every = 3;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATASET", a->dataset,
                  "A folder of labelled sequences (its training split when it names one)")
      ->required();
  cmd->add_option("--out", a->out, "Observation table JSON to write")->required();
  cmd->add_option("--from", a->source,
                  "The volume the labels are held against: truth (the simulator's, recorded) or "
                  "groundtruth (groundtruth.csv)")
      ->check(CLI::IsMember({"groundtruth", "truth"}))
      ->capture_default_str();
  cmd->add_option("--edge-px", a->edge_px, "Width of the edge class round the expected liquid")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  cmd->add_option("--every", a->every, "Use every N-th frame")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--detections", a->detections,
                  "Fit to a colour detector's saved detections (detections/MODEL, from `decant-cli "
                  "detect`) instead of the thermal labels: the table for --method "
                  "model-based-detector");
  Bind(cmd, [a]() {
    const std::vector<fs::path> dirs = DatasetSequences(a->dataset);
    estimation::LabelRates all;
    nlohmann::json per_container = nlohmann::json::object(), names = nlohmann::json::array();
    std::map<std::string, estimation::LabelRates> by_container;
    ProgressBar bar("sequences");
    for (std::size_t k = 0; k < dirs.size(); ++k) {
      eval::SequenceContext context = Open(dirs[k].string());
      if (a->detections.empty() && !context.has_labels())
        throw InputError("'" + dirs[k].string() + "': no labels (run `decant-cli label` first)");
      const estimation::LabelRates r = eval::CountLabelRates(
          context, ReferenceSeries(dirs[k], a->source), a->edge_px, a->every, a->detections);
      all.Add(r);
      by_container[context.container().definition().id].Add(r);
      names.push_back(dirs[k].filename().string());
      bar.Update(static_cast<int>(k + 1), static_cast<int>(dirs.size()));
    }
    bar.Finish();
    const std::string provenance =
        "fitted to " + std::to_string(all.frames) + " frames of " + std::to_string(dirs.size()) +
        " sequence(s) of " + a->dataset + " (" +
        (a->detections.empty() ? std::string("labels") : "detections by " + a->detections) +
        " against " + a->source + ")";
    const estimation::ObservationTable table = all.Table(a->edge_px, provenance);
    table.Save(a->out);
    for (const auto& [id, r] : by_container) {
      nlohmann::json c;
      const char* classes[] = {"not", "edge", "liquid"};
      for (int i = 0; i < 3; ++i)
        c[std::string("liquid_given_") + classes[i]] =
            r.pixels[i] > 0 ? nlohmann::json(r.labelled[i] / r.pixels[i]) : nlohmann::json();
      c["frames"] = r.frames;
      per_container[id] = c;
    }
    Output out;
    out.json = table.ToJson();
    out.json["out"] = a->out;
    out.json["sequences"] = names;
    out.json["per_container"] = per_container;
    std::ostringstream text;
    text << "wrote " << a->out << ": P(labelled | liquid) " << table.liquid_given_liquid
         << ", | edge " << table.liquid_given_edge << ", | not " << table.liquid_given_not << "; "
         << provenance << "\n";
    out.text = text.str();
    return out;
  });
}

void AddTrainTransition(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "train-transition", "Learn the HMM's transition P(v_t | v_t-1) from recorded sequences");
  struct Args {
    std::string dataset, out, source = "groundtruth";
    int bins = 20;
    double max_ml = 400.0, smoothing = 1.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATASET", a->dataset, "A folder of sequences")->required();
  cmd->add_option("--out", a->out, "Transition JSON to write")->required();
  cmd->add_option("--from", a->source, "groundtruth (groundtruth.csv) or truth (the simulator's)")
      ->check(CLI::IsMember({"groundtruth", "truth"}))
      ->capture_default_str();
  cmd->add_option("--bins", a->bins, "Histogram bins")->capture_default_str();
  cmd->add_option("--max-ml", a->max_ml, "Top of the histogram, ml")->capture_default_str();
  cmd->add_option("--smoothing", a->smoothing, "Added to every plausible move's count")
      ->capture_default_str();
  Bind(cmd, [a]() {
    std::vector<std::vector<double>> series;
    std::vector<std::string> names;
    for (const auto& dir : DatasetSequences(a->dataset)) {
      std::vector<double> s = ReferenceSeries(dir, a->source);
      series.push_back(std::move(s));
      names.push_back(dir.filename().string());
    }
    if (series.empty()) throw InputError("dataset '" + a->dataset + "': no sequences");
    const estimation::VolumeBins bins{0.0, a->max_ml, a->bins};
    std::string provenance = "learned from " + std::to_string(series.size()) + " sequence(s) of " +
                             a->dataset + " (" + a->source + ")";
    const auto T = estimation::TransitionModel::Learn(bins, series, a->smoothing, provenance);
    T.Save(a->out);
    Output out;
    out.json = {{"sequences", names},
                {"out", a->out},
                {"provenance", T.provenance()},
                {"stay_probability_bin_5", T(5, 5)}};
    out.text = "wrote " + a->out + ": " + T.provenance() + "\n";
    return out;
  });
}

void AddTrainOutflow(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "train-outflow",
      "Fit the source cup's outflow (how fast the target fills at each wrist angle) to recorded "
      "pours: the filter's prior for --outflow");
  struct Args {
    std::vector<std::string> datasets;
    std::string out, source = "groundtruth";
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATASET", a->datasets,
                  "Folders of sequences (each one's training split when it names one)")
      ->required();
  cmd->add_option("--out", a->out, "Outflow model JSON to write")->required();
  cmd->add_option("--from", a->source,
                  "groundtruth (groundtruth.csv, the thermal camera's) or truth (the simulator's)")
      ->check(CLI::IsMember({"groundtruth", "truth"}))
      ->capture_default_str();
  Bind(cmd, [a]() {
    std::vector<estimation::OutflowSeries> pours;
    for (const std::string& dataset : a->datasets) {
      for (const auto& dir : DatasetSequences(dataset)) {
        const dataset::SequenceReader reader(dir);
        estimation::OutflowSeries p;
        p.name = dir.string();
        p.initial_ml = reader.meta().initial_volume_ml;
        p.frame_rate_hz = reader.meta().frame_rate_hz;
        if (!(p.initial_ml > 0.0))
          throw InputError("'" + dir.string() + "': its meta.json gives no initial_volume_ml");
        for (const auto& r : reader.records())
          p.wrist_rad.push_back(r.wrist_angle_rad);
        p.target_ml = ReferenceSeries(dir, a->source);
        pours.push_back(std::move(p));
      }
    }
    std::string datasets;
    for (const std::string& d : a->datasets) {
      if (!datasets.empty()) datasets += ", ";
      datasets += d;
    }
    const estimation::OutflowModel m =
        estimation::FitOutflow(pours, "fitted to " + std::to_string(pours.size()) + " pour(s) of " +
                                          datasets + " (" + a->source + ")");
    m.Save(a->out);
    Output out;
    out.json = m.ToJson();
    out.json["out"] = a->out;
    std::ostringstream text;
    text << "wrote " << a->out << ": pours at a wrist angle of " << m.lip_rad << " rad "
         << (m.lip_rad_per_100ml < 0 ? "minus " : "plus ") << std::abs(m.lip_rad_per_100ml)
         << " per 100 ml in the source, " << m.gain_ml_s << " ml/s x (past it)^" << m.exponent
         << ", landing " << m.lag_s << " s later; " << m.rmse_ml << " ml RMSE per frame over "
         << m.sequences << " pour(s)\n";
    out.text = text.str();
    return out;
  });
}

}  // namespace

void AddEstimationCommands(CLI::App& app) {
  AddTrainTransition(app);
  AddTrainOutflow(app);
  AddTrainObservation(app);
  AddGroundTruth(app);
  AddEstimate(app);
  AddEvaluate(app);
}

}  // namespace decant::cli
