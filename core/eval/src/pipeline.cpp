#include "decant/eval/pipeline.h"

#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/base/line_fit.h"
#include "decant/base/number_format.h"
#include "decant/base/staged_output.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/label_layer.h"
#include "decant/eval/detection.h"
#include "decant/eval/plot.h"
#include "decant/eval/volume.h"
#include "decant/sensors/camera.h"
#include "decant/sensors/regions.h"
#include "decant/stages/stages.h"

namespace decant::eval {
namespace fs = std::filesystem;

namespace {

void WriteText(const fs::path& path, const std::string& text) {
  dataset::WriteFileAtomically(path, text);
}

std::vector<double> TrueTarget(const dataset::SequenceReader& r) {
  std::vector<double> v;
  for (const auto& rec : r.records())
    v.push_back(rec.truth ? rec.truth->target_ml : std::nan(""));
  return v;
}

// The scale and up axis the recording read its target mesh with (sequences from before
// truth.target_mesh_load: as the file is).
geometry::MeshLoadOptions TargetMeshLoad(const dataset::SequenceReader& sequence) {
  geometry::MeshLoadOptions load;
  const nlohmann::json& truth = sequence.meta().truth;
  if (!truth.contains("target_mesh_load")) return load;
  const JsonFields f(truth["target_mesh_load"],
                     "sequence '" + sequence.dir().string() +
                         "': truth.target_mesh_load = " + truth["target_mesh_load"].dump(),
                     "truth.target_mesh_load");
  load.scale = f.Number("scale");
  try {
    load.up = geometry::ParseUpAxis(f.String("up"));
  } catch (const InputError&) {
    f.Fail(f.Name("up"), "\"z\" or \"y\"");
  }
  try {
    load.Validate();
  } catch (const InputError&) {
    f.Fail(f.Name("scale"), "a number in (0, 1000]");
  }
  return load;
}

// The located container, kept in cache/located.json: locating takes a quarter of a second (the
// ICP over twelve yaws; over a second before stop 41), and every offline command on the sequence
// paid it again for the same answer.
// The answer depends only on the first depth frame, the depth and RGB cameras, the container's
// mesh and the locator itself, so those are the key; any other key, a damaged file or one of
// another version is located afresh and written over. Only a found container is kept.
constexpr int kLocatedCacheVersion = 1;

nlohmann::json LocatedKey(const dataset::SequenceReader& reader, const cv::Mat& depth_mm,
                          const geometry::Container& container) {
  Fnv1a depth;
  const cv::Mat d = depth_mm.isContinuous() ? depth_mm : depth_mm.clone();
  depth.Mix(d.data, d.total() * d.elemSize());
  // The solid's exact coordinates (dataset::MeshHash rounds them to 0.1 um, and the ICP could
  // tell two meshes apart that it cannot).
  Fnv1a mesh;
  const geometry::TriangleMesh& solid = container.solid();
  mesh.Mix(solid.vertices.data(), solid.vertices.size() * sizeof(solid.vertices[0]));
  mesh.Mix(solid.triangles.data(), solid.triangles.size() * sizeof(solid.triangles[0]));
  const nlohmann::json cameras = reader.meta().ToJson()["cameras"];
  return {{"locator_version", perception::kLocatorVersion},
          {"libraries", perception::LocatorLibraries()},
          {"depth_frame_0", depth.Hex()},
          {"depth_camera", cameras["depth"]},
          {"rgb_camera", cameras["rgb"]},
          {"mesh", mesh.Hex()}};
}

std::optional<perception::LocateResult> ReadLocated(const fs::path& file, const nlohmann::json& key,
                                                    const geometry::Container& container,
                                                    const sensors::Camera& rgb) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("format") != "decant-located-cache" || j.at("version") != kLocatedCacheVersion ||
        j.at("key") != key)
      return std::nullopt;
    const nlohmann::json& r = j.at("result");
    perception::LocateResult located;
    located.status = perception::LocateStatus::kOk;
    located.message = r.at("message").get<std::string>();
    // Poses as the sequence's cameras are written (row-major 4 x 4); a short array throws.
    located.X_CR = sensors::FromRowMajor(r.at("X_CR").get<std::array<double, 16>>());
    located.X_WR = sensors::FromRowMajor(r.at("X_WR").get<std::array<double, 16>>());
    located.yaw_rad = r.at("yaw_rad").get<double>();
    located.yaw_ambiguous = r.at("yaw_ambiguous").get<bool>();
    located.fit_rmse_m = r.at("fit_rmse_m").get<double>();
    located.cloud_points = r.at("cloud_points").get<int>();
    located.plane_points = r.at("plane_points").get<int>();
    located.cluster_points = r.at("cluster_points").get<int>();
    const auto& plane = r.at("plane_C");
    for (int i = 0; i < 4; ++i)
      located.plane_C(i) = plane.at(static_cast<std::size_t>(i)).get<double>();
    // The first locate's timings, as it took them.
    located.seconds = r.at("seconds").get<double>();
    for (const auto& s : r.at("stage_seconds"))
      located.stage_seconds.emplace_back(s.at(0).get<std::string>(), s.at(1).get<double>());
    // What the locator itself does last, from the pose it found: a few tens of milliseconds.
    located.regions = perception::LabelRegions(container, located.X_WR, rgb);
    return located;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

void WriteLocated(const fs::path& file, const nlohmann::json& key,
                  const perception::LocateResult& located) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& [name, seconds] : located.stage_seconds)
    stages.push_back({name, seconds});
  const nlohmann::json j = {
      {"format", "decant-located-cache"},
      {"version", kLocatedCacheVersion},
      {"key", key},
      {"result",
       {{"message", located.message},
        {"X_CR", sensors::ToRowMajor(located.X_CR)},
        {"X_WR", sensors::ToRowMajor(located.X_WR)},
        {"yaw_rad", located.yaw_rad},
        {"yaw_ambiguous", located.yaw_ambiguous},
        {"fit_rmse_m", located.fit_rmse_m},
        {"cloud_points", located.cloud_points},
        {"plane_points", located.plane_points},
        {"cluster_points", located.cluster_points},
        {"plane_C",
         {located.plane_C(0), located.plane_C(1), located.plane_C(2), located.plane_C(3)}},
        {"seconds", located.seconds},
        {"stage_seconds", stages}}}};
  // A cache that cannot be written (a read-only dataset, a full disk) costs the next command the
  // locating again, nothing more.
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  try {
    WriteText(file, j.dump() + "\n");
  } catch (const InputError&) {
  }
}

perception::LocateResult LocateCached(const dataset::SequenceReader& reader,
                                      const geometry::Container& container) {
  const sensors::Frame f = reader.ReadFrame(0, dataset::kDepth);
  const nlohmann::json key = LocatedKey(reader, f.depth_mm, container);
  const fs::path file = LocatedCachePath(reader.dir());
  if (auto hit = ReadLocated(file, key, container, reader.meta().rgb)) return std::move(*hit);
  perception::LocateResult located =
      perception::LocateContainer(f.depth_mm, reader.meta().depth, container, reader.meta().rgb);
  if (located.ok()) WriteLocated(file, key, located);
  return located;
}

}  // namespace

fs::path LocatedCachePath(const fs::path& sequence) {
  return sequence / "cache" / "located.json";
}

geometry::Container SequenceContainer(const dataset::SequenceReader& sequence,
                                      const fs::path& resources, const std::string& id,
                                      const std::string& mesh) {
  const dataset::SequenceMeta& meta = sequence.meta();
  if (!mesh.empty()) return geometry::Container::FromMeshFile(mesh, {});
  const std::string want = id.empty() ? meta.container_id : id;
  for (auto& d : geometry::ReadContainerCatalog(resources / "containers")) {
    if (d.id == want) return geometry::Container(std::move(d));
  }
  if (meta.truth.contains("target_mesh") && meta.truth["target_mesh"].is_string()) {
    const fs::path file = dataset::FileInSequence(
        sequence.dir(), meta.truth["target_mesh"].get<std::string>(), "truth.target_mesh");
    try {
      return geometry::Container::FromMeshFile(file, TargetMeshLoad(sequence));
    } catch (const InputError& e) {
      if (meta.truth.contains("target_mesh_load")) throw;
      // Recorded before the recorder kept how it read the mesh: it was read as the file is.
      throw InputError(std::string(e.what()) + "; if this sequence was recorded with --scale or " +
                       "--up, put them in its meta.json as truth.target_mesh_load, e.g. " +
                       "{\"scale\": 0.001, \"up\": \"z\"}");
    }
  }
  throw InputError("container '" + want +
                   "' is not built in; give its mesh (--container-mesh FILE)");
}

SequenceContext::SequenceContext(const fs::path& dir, geometry::Container container)
    : reader_(dir), container_(std::move(container)), located_(LocateCached(reader_, container_)) {}

bool SequenceContext::has_labels() const {
  return reader_.frame_count() > 0 && fs::exists(dataset::LabelsDir(reader_.dir()) /
                                                 dataset::FrameFileName(reader_.frame_count() - 1));
}

cv::Mat SequenceContext::Labels(int frame) const {
  // A person's correction (the label layer) wins over the thermal label.
  const fs::path edited = reader_.dir() / "labels_edited" / dataset::FrameFileName(frame);
  const fs::path p = fs::exists(edited)
                         ? edited
                         : dataset::LabelsDir(reader_.dir()) / dataset::FrameFileName(frame);
  if (!fs::exists(p))
    throw InputError("'" + p.string() + "': missing (run `decant-cli label` first)");
  const auto& k = reader_.meta().rgb.intrinsics;
  return dataset::ReadLabel(p, {k.width, k.height});
}

bool SequenceContext::LabelEdited(int frame) const {
  return fs::exists(reader_.dir() / "labels_edited" / dataset::FrameFileName(frame));
}

std::optional<estimation::LabelCamera> SequenceContext::ThermalLabelCamera() const {
  const auto& meta = reader_.meta();
  if (!meta.has_thermal || !located_.ok()) return std::nullopt;
  // Offline labels say how they were registered; a live pour's were registered as its rig said.
  // (A live pour's labels.json before it named its registration names none.)
  // A provenance file that does not read says nothing: the sequence's calibration decides.
  std::optional<dataset::LabelsProvenance> provenance;
  try {
    provenance = dataset::ReadLabelsProvenance(reader_.dir());
  } catch (const InputError&) {
  }
  if (provenance && !provenance->calibration.empty()) {
    if (provenance->calibration.rfind(perception::kCameraGeometryRegistration, 0) != 0)
      return std::nullopt;
  } else if (!meta.calibration.empty()) {
    return std::nullopt;
  }
  return estimation::LabelCamera{
      meta.thermal,
      perception::SurfaceRegistration(meta.rgb, meta.thermal, located_.X_WR.translation().z(),
                                      container_.cavity().rim_height_m())
          .thermal_to_rgb};
}

SequenceObserver::SequenceObserver(const SequenceContext& context,
                                   const estimation::VolumeBins& bins,
                                   const estimation::ObservationTable& table)
    : context_(context),
      rgb_(context.container(), context.located().X_WR, context.reader().meta().rgb, bins, table) {
  if (const auto camera = context.ThermalLabelCamera()) {
    thermal_.emplace(context.container(), context.located().X_WR, context.reader().meta().rgb, bins,
                     table, &*camera);
  }
}

const estimation::ModelBasedObserver& SequenceObserver::For(int frame) const {
  return thermal_ && !context_.LabelEdited(frame) ? *thermal_ : rgb_;
}

std::vector<double> SequenceObserver::LogLikelihood(int frame) const {
  return For(frame).LogLikelihood(context_.Labels(frame));
}

perception::ThermalLabeller SequenceContext::Labeller(const fs::path& calibration_file,
                                                      const perception::ThermalLabelOptions& o,
                                                      std::string* region) const {
  const auto& meta = reader_.meta();
  cv::Mat regions;
  if (region) *region = "located container";
  if (located_.ok()) {
    regions = located_.regions;
  } else if (region) {
    *region = "whole image (" + located_.message + ")";
  }
  const fs::path meta_cal =
      meta.calibration.empty()
          ? fs::path()
          : dataset::FileInSequence(reader_.dir(), meta.calibration, "calibration");
  std::string cal_file;
  if (!calibration_file.empty()) {
    cal_file = calibration_file.string();
  } else if (!meta_cal.empty() && fs::exists(meta_cal)) {
    cal_file = meta_cal.string();
  }
  if (!meta.has_thermal)
    throw InputError("sequence '" + reader_.dir().string() +
                     "': no thermal camera (a colour-only rig), so nothing to label thermally; "
                     "use a colour detector (decant-cli detect) or label by hand in the GUI");
  const double table_z = located_.ok() ? located_.X_WR.translation().z() : 0.0;
  return perception::ThermalLabeller(meta.rgb, meta.thermal, meta.thermal_scale, cal_file, table_z,
                                     container_.cavity().rim_height_m(), regions, o);
}

LabelStats SequenceContext::WriteThermalLabels(const fs::path& calibration_file,
                                               const perception::ThermalLabelOptions& o) {
  LabelStats stats;
  const perception::ThermalLabeller labeller = Labeller(calibration_file, o, &stats.region);
  stats.calibration = labeller.calibration_description();
  // All frames go to labels.partial/, which replaces labels/ only once it is whole: a run that
  // fails at frame 40 leaves the old labels (or none), never 40 new ones mixed with old.
  StagedOutputs staged(/*overwrite=*/true);
  const fs::path labels = staged.Add(dataset::LabelsDir(reader_.dir()));
  fs::create_directories(labels);
  const cv::Mat inner =
      located_.ok() ? cv::Mat(located_.regions == sensors::kRegionInner) : cv::Mat();
  double iou = 0.0, iou_inner = 0.0;
  int inner_frames = 0;
  for (int i = 0; i < reader_.frame_count(); ++i) {
    const sensors::Frame f = reader_.ReadFrame(i, dataset::kThermal | dataset::kTruthMask);
    const auto lab = labeller.Label(f.thermal);
    dataset::WriteLabel(labels / dataset::FrameFileName(i), lab.mask);
    if (!f.truth_mask.empty() && cv::countNonZero(f.truth_mask) > 0) {
      iou += perception::MaskIoU(lab.mask, f.truth_mask);
      ++stats.frames_with_liquid;
      if (!inner.empty() && cv::countNonZero(f.truth_mask & inner) > 0) {
        iou_inner += perception::MaskIoU(lab.mask & inner, f.truth_mask & inner);
        ++inner_frames;
      }
    }
    ++stats.frames;
  }
  if (stats.frames_with_liquid > 0) stats.mean_iou = iou / stats.frames_with_liquid;
  if (inner_frames > 0) stats.mean_iou_in_container = iou_inner / inner_frames;
  dataset::LabelsProvenance provenance;
  provenance.method = "thermal adaptive threshold";
  provenance.fraction = o.fraction;
  provenance.offset_c = o.offset_c;
  provenance.min_contrast_c = o.min_contrast_c;
  provenance.calibration = stats.calibration;
  provenance.region = stats.region;
  provenance.frames = stats.frames;
  dataset::WriteLabelsProvenance(labels, provenance);
  staged.Commit();
  return stats;
}

estimation::LabelRates CountLabelRates(SequenceContext& context,
                                       const std::vector<double>& reference_ml, int edge_px,
                                       int every, const std::string& detections) {
  const dataset::SequenceReader& reader = context.reader();
  if (static_cast<int>(reference_ml.size()) != reader.frame_count())
    throw InputError("sequence '" + reader.dir().string() +
                     "': " + std::to_string(reference_ml.size()) + " reference volumes for " +
                     std::to_string(reader.frame_count()) + " frames");
  if (!context.located().ok())
    throw InputError("sequence '" + reader.dir().string() + "': " + context.located().message);
  if (every < 1) throw InputError("every: expected >= 1");
  // 1 ml bins, so that each frame is classed at its own volume, not a bin centre.
  estimation::ObservationTable table;
  table.edge_px = edge_px;
  const estimation::VolumeBins fine{0.0, 400.0, 400};
  estimation::LabelRates rates;
  if (!detections.empty()) {
    dataset::ReadDetectionsProvenance(reader.dir(), detections);  // finished, or say what to run
    const estimation::ModelBasedObserver observer(context.container(), context.located().X_WR,
                                                  reader.meta().rgb, fine, table);
    for (int i = 0; i < reader.frame_count(); i += every) {
      cv::Mat p;
      dataset::ReadDetection(reader.dir(), detections, i).convertTo(p, CV_32FC1, 1.0 / 255.0);
      observer.CountLabels(p, fine.BinOf(reference_ml[i]), rates);
    }
    return rates;
  }
  const SequenceObserver observer(context, fine, table);
  for (int i = 0; i < reader.frame_count(); i += every)
    observer.For(i).CountLabels(context.Labels(i), fine.BinOf(reference_ml[i]), rates);
  return rates;
}

double Rmse(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    sum += (a[i] - b[i]) * (a[i] - b[i]);
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : std::nan("");
}

double Mae(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    sum += std::abs(a[i] - b[i]);
    ++n;
  }
  return n > 0 ? sum / n : std::nan("");
}

namespace {

std::vector<std::pair<double, double>> ScalePairs(const dataset::SequenceReader& reader,
                                                  const std::vector<double>& raw) {
  // Recorded readings and a person's anchors (the label layer's), anchors winning.
  std::vector<std::pair<double, double>> pairs;
  for (const auto& [frame, ml] : dataset::EffectiveScaleReadings(reader))
    pairs.emplace_back(raw[frame], ml);
  return pairs;
}

// Least squares y = slope x + intercept; an offset alone when the readings do not spread.
void FitLine(const std::vector<std::pair<double, double>>& pairs, double* slope,
             double* intercept) {
  *slope = 1.0;
  *intercept = 0.0;
  if (pairs.empty()) return;
  const LineFit fit = LineFit::Of(pairs);
  *slope = std::clamp(fit.sxx > 1.0 ? fit.slope() : 1.0, 0.5, 2.0);
  *intercept = fit.mean_y - *slope * fit.mean_x;
}

// Applies the correction and writes groundtruth.csv and groundtruth.json.
void Apply(const dataset::SequenceReader& reader, GroundTruth* gt) {
  gt->volume_ml.clear();
  for (double v : gt->viterbi_ml)
    gt->volume_ml.push_back(std::max(0.0, gt->slope * v + gt->intercept));
  if (reader.has_truth()) gt->rmse_vs_truth_ml = Rmse(gt->volume_ml, TrueTarget(reader));
  std::vector<dataset::GroundTruthRow> rows;
  for (int i = 0; i < reader.frame_count(); ++i)
    rows.push_back({i, reader.record(i).time_s, gt->viterbi_ml[i], gt->volume_ml[i]});
  dataset::WriteGroundTruth(reader.dir(), rows);
  nlohmann::json provenance = gt->provenance;
  provenance["scale_readings"] = gt->scale_readings;
  provenance["slope"] = gt->slope;
  provenance["intercept_ml"] = gt->intercept;
  WriteText(reader.dir() / "groundtruth.json", provenance.dump(2) + "\n");
}

}  // namespace

void CorrectPerContainer(
    const std::vector<std::pair<const SequenceContext*, GroundTruth*>>& items) {
  std::map<std::string, std::vector<std::pair<double, double>>> by_container;
  for (const auto& [c, gt] : items) {
    auto pairs = ScalePairs(c->reader(), gt->viterbi_ml);
    auto& all = by_container[c->container().definition().id];
    all.insert(all.end(), pairs.begin(), pairs.end());
  }
  for (const auto& [c, gt] : items) {
    const std::string id = c->container().definition().id;
    const auto& pairs = by_container[id];
    FitLine(pairs, &gt->slope, &gt->intercept);
    gt->scale_readings = static_cast<int>(pairs.size());
    gt->provenance["correction"] =
        "fitted per container (" + id + ") to the scale readings of all its sequences";
    Apply(c->reader(), gt);
  }
}

GroundTruth ComputeGroundTruth(SequenceContext& c, const GroundTruthOptions& o) {
  if (!c.located().ok()) throw InputError("ground truth: " + c.located().message);
  if (!c.has_labels()) c.WriteThermalLabels();
  const auto& reader = c.reader();
  const SequenceObserver observer(c, o.bins, o.table);
  std::vector<std::vector<double>> lls;
  lls.reserve(reader.frame_count());
  for (int i = 0; i < reader.frame_count(); ++i) {
    if (o.progress) o.progress(i, reader.frame_count());
    lls.push_back(observer.LogLikelihood(i));
  }
  if (o.progress) o.progress(reader.frame_count(), reader.frame_count());
  const auto transition = estimation::TransitionModel::Default(o.bins, reader.meta().frame_rate_hz);
  const estimation::ViterbiResult path = estimation::Viterbi(transition, lls);
  GroundTruth gt;
  gt.viterbi_ml = path.volume_ml;
  gt.skipped_frames = path.skipped_frames;
  gt.provenance = {
      {"method", "thermal labels, model-based observation, Viterbi, linear scale correction"},
      {"bins", {{"min_ml", o.bins.min_ml}, {"max_ml", o.bins.max_ml}, {"count", o.bins.count}}},
      {"table",
       {{"liquid_given_liquid", o.table.liquid_given_liquid},
        {"liquid_given_not", o.table.liquid_given_not}}},
      {"transition", transition.provenance()},
      {"skipped_frames", gt.skipped_frames}};
  const auto pairs = ScalePairs(reader, gt.viterbi_ml);
  FitLine(pairs, &gt.slope, &gt.intercept);
  gt.scale_readings = static_cast<int>(pairs.size());
  gt.provenance["correction"] = "fitted to this sequence's own scale readings";
  gt.provenance["scale_anchors"] = dataset::LabelLayer(reader.dir()).ScaleAnchors().size();
  Apply(reader, &gt);
  return gt;
}

std::string EstimateName(const EstimatorOptions& o) {
  if (o.kind == estimation::EstimatorKind::kModelFree && !o.volume_model.empty())
    return fs::absolute(o.volume_model).lexically_normal().filename().string();
  return estimation::ToString(o.kind);
}

namespace {
// The pour's stage options (stages.h) these estimator options mean.
stages::StageOptions StageOptionsOf(const EstimatorOptions& o) {
  stages::StageOptions s;
  s.estimator = o.kind;
  s.bins = o.bins;
  s.table = o.table;
  s.transition = o.transition.value_or(fs::path());
  s.outflow = o.outflow;
  s.outflow_weight = o.outflow_weight;
  s.likelihood_scale = o.likelihood_scale;
  if (o.kind == estimation::EstimatorKind::kModelBasedThermal) return s;
  if (o.detector_model.empty())
    throw InputError(std::string("estimator '") + estimation::ToString(o.kind) +
                     "': needs a colour detector (detector_model)");
  s.detector = stages::DetectorKindOfModel(o.detector_model);
  s.detector_model = o.detector_model;
  s.roi = o.roi;
  s.volume_model = o.volume_model;
  return s;
}
}  // namespace

void EstimatorOptions::Validate() const {
  StageOptionsOf(*this).Validate();
}

EstimateSeries RunEstimator(SequenceContext& c, const EstimatorOptions& o) {
  const bool thermal = o.kind == estimation::EstimatorKind::kModelBasedThermal;
  if (!c.located().ok()) throw InputError("estimate: " + c.located().message);
  if (thermal && !c.has_labels()) c.WriteThermalLabels();
  const auto& reader = c.reader();
  // One frame in, the filter's estimate after it out, as the estimator would have had it live.
  std::function<estimation::Estimate(int)> step;
  std::optional<SequenceObserver> labels_observer;
  std::optional<estimation::HistogramFilter> filter;
  std::unique_ptr<perception::LiquidDetector> detector;
  std::unique_ptr<estimation::VolumeEstimator> estimator;
  stages::StageOptions stage_options;
  if (thermal) {
    // The recorded labels, corrected where a person corrected them, rather than the thermal
    // images labelled again: each frame observed from the camera that saw its label.
    labels_observer.emplace(c, o.bins, o.table);
    filter.emplace(stages::LoadTransition(o.transition.value_or(fs::path()), o.bins,
                                          reader.meta().frame_rate_hz));
    step = [&](int i) { return filter->Update(labels_observer->LogLikelihood(i)); };
  } else {
    // A pour's own stages (stages.h), over the recorded frames.
    stage_options = StageOptionsOf(o);
    stage_options.Validate();
    stages::StageSetup setup{&reader.meta(), "",          &c.container(), &c.located(),
                             &stage_options, std::nullopt};
    if (reader.meta().initial_volume_ml > 0.0) setup.source_ml = reader.meta().initial_volume_ml;
    detector = stages::MakeDetector(setup);
    estimator = stages::MakeEstimator(setup);
    const unsigned streams = detector->channels() | estimator->channels();
    step = [&, streams](int i) {
      const sensors::Frame f = reader.ReadFrame(i, streams);
      return estimator->Update(detector->Detect(f), f);
    };
  }
  EstimateSeries s;
  std::vector<dataset::EstimateRow> rows;
  for (int i = 0; i < reader.frame_count(); ++i) {
    const estimation::Estimate e = step(i);
    s.time_s.push_back(reader.record(i).time_s);
    s.median_ml.push_back(e.median_ml);
    s.spread_ml.push_back(e.spread_ml);
    s.skipped_frames += e.skipped ? 1 : 0;
    rows.push_back({i, s.time_s.back(), e.median_ml, e.spread_ml, e.skipped});
  }
  dataset::WriteEstimates(reader.dir(), EstimateName(o), rows);
  // Against the ground-truth column, when there is one.
  if (fs::is_regular_file(dataset::GroundTruthPath(reader.dir()))) {
    const std::vector<double> gt = dataset::ReadGroundTruthVolumes(reader.dir());
    if (gt.size() == s.median_ml.size()) {
      s.rmse_ml = Rmse(s.median_ml, gt);
      s.mae_ml = Mae(s.median_ml, gt);
      s.final_error_ml = s.median_ml.back() - gt.back();
    }
  }
  if (reader.has_truth()) {
    const auto truth = TrueTarget(reader);
    s.rmse_vs_truth_ml = Rmse(s.median_ml, truth);
    s.final_error_vs_truth_ml = s.median_ml.back() - truth.back();
  }
  return s;
}

void WriteVolumePlot(const fs::path& png, const std::string& title, const std::vector<double>& t,
                     const std::vector<PlotSeries>& series) {
  double vmax = 50.0;
  for (const auto& s : series) {
    for (double v : s.values) {
      if (std::isfinite(v)) vmax = std::max(vmax, v);
    }
  }
  PlotOptions options;
  options.width_px = 900;
  options.height_px = 500;
  options.legend = LegendPlace::kTopLeft;
  Plot plot(title, options);
  // A sequence of one frame still gets an axis.
  plot.SetXAxis({"time (s)", 0.0, !t.empty() && t.back() > 0.0 ? t.back() : 1.0, 0.0, 0});
  // Every 50 ml, as the paper's Figure 7; past 1000 ml, a step of the helper's choosing.
  plot.SetYAxis(
      {"volume (ml)", 0.0, std::ceil(vmax / 50.0) * 50.0, vmax <= 1000.0 ? 50.0 : 0.0, 0});
  for (const auto& s : series) {
    const auto n = static_cast<std::ptrdiff_t>(std::min(t.size(), s.values.size()));
    plot.AddLine(s.name, {t.begin(), t.begin() + n}, {s.values.begin(), s.values.begin() + n},
                 cv::Scalar(s.bgr[0], s.bgr[1], s.bgr[2]));
  }
  plot.Write(png);
}

}  // namespace decant::eval
