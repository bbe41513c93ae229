#include "decant/eval/volume.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/base/json_file.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/sequence.h"
#include "decant/estimation/estimator.h"
#include "decant/eval/detection.h"
#include "decant/eval/plot.h"
#include "decant/sensors/image_file.h"

namespace decant::eval {
namespace fs = std::filesystem;

namespace {

std::string FileBytes(const fs::path& path) {
  return ReadWholeFile(path).value_or(std::string());
}

std::string Signature(const fs::path& seq, const std::string& detections) {
  Fnv1a h;
  for (const std::string& file :
       {std::string("meta.json"), std::string("frames.csv"), std::string("groundtruth.csv"),
        // "detections/<model>/detections.json": the same bytes as every cache before, so that
        // they stay valid.
        dataset::DetectionsProvenancePath({}, detections).generic_string()}) {
    const std::string bytes = FileBytes(seq / file);
    h.Mix(file.data(), file.size());
    h.Mix(bytes.data(), bytes.size());
  }
  return h.Hex();
}

std::optional<learning::VolumeSequence> ReadCache(const fs::path& path,
                                                  const nlohmann::json& expected, int channels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string line;
  if (!std::getline(in, line)) return std::nullopt;
  try {
    if (nlohmann::json::parse(line) != expected) return std::nullopt;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
  const int n = expected["frames"].get<int>(), size = expected["size_px"].get<int>();
  cv::Mat block(n * size, size, CV_8UC(channels));
  in.read(reinterpret_cast<char*>(block.data),
          static_cast<std::streamsize>(block.total() * block.elemSize()));
  learning::VolumeSequence s;
  s.volume_ml.resize(n);
  in.read(reinterpret_cast<char*>(s.volume_ml.data()),
          static_cast<std::streamsize>(n * sizeof(double)));
  if (!in || in.peek() != std::char_traits<char>::eof()) return std::nullopt;
  for (int i = 0; i < n; ++i)
    s.input.push_back(block.rowRange(i * size, (i + 1) * size));
  return s;
}

void WriteCache(const fs::path& path, const nlohmann::json& header,
                const learning::VolumeSequence& s) {
  std::string bytes = header.dump() + "\n";
  for (const cv::Mat& m : s.input)
    bytes.append(reinterpret_cast<const char*>(m.data), m.total() * m.elemSize());
  bytes.append(reinterpret_cast<const char*>(s.volume_ml.data()),
               s.volume_ml.size() * sizeof(double));
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  try {  // a read-only dataset only costs the next run the crops
    dataset::WriteFileAtomically(path, bytes);
  } catch (const InputError&) {
  }
}

}  // namespace

learning::VolumeSequence LoadVolumeFrames(const SequenceContext& context,
                                          const std::string& detections,
                                          const learning::VolumeNetConfig& config,
                                          const perception::RoiOptions& roi_options,
                                          const std::function<void(int, int)>& progress,
                                          bool* cached) {
  const auto& reader = context.reader();
  const int n = reader.frame_count();
  const dataset::DetectionsProvenance made =
      dataset::ReadDetectionsProvenance(reader.dir(), detections);
  if (made.frames != n)
    throw InputError("sequence '" + reader.dir().string() + "': the detections by '" + detections +
                     "' cover " + std::to_string(made.frames) + " frames of " + std::to_string(n) +
                     " (run `decant-cli detect " + reader.dir().string() + " --model " +
                     detections + "` again)");
  const std::vector<double> volume = dataset::ReadGroundTruthVolumes(reader.dir());
  if (static_cast<int>(volume.size()) != n)
    throw InputError("'" + (reader.dir() / "groundtruth.csv").string() +
                     "': " + std::to_string(volume.size()) + " rows for " + std::to_string(n) +
                     " frames (run `decant-cli groundtruth` again)");
  const cv::Rect roi = SequenceRoi(context, roi_options);
  const int channels = learning::Channels(config.inputs);
  const nlohmann::json header = {{"format", "decant-volume-cache"},
                                 {"version", kVolumeCacheVersion},
                                 {"inputs", learning::ToString(config.inputs)},
                                 {"size_px", config.input_size_px},
                                 {"roi", {roi.x, roi.y, roi.width, roi.height}},
                                 {"frames", n},
                                 {"signature", Signature(reader.dir(), detections)}};
  const fs::path cache = reader.dir() / "cache" /
                         ("volume-" + detections + "-" + learning::ToString(config.inputs) + "-" +
                          std::to_string(config.input_size_px) + "px.bin");
  if (auto hit = ReadCache(cache, header, channels)) {
    hit->id = reader.dir().filename().string();
    if (progress) progress(n, n);
    if (cached) *cached = true;
    return std::move(*hit);
  }
  if (cached) *cached = false;
  learning::VolumeSequence s;
  s.id = reader.dir().filename().string();
  s.volume_ml = volume;
  const unsigned streams = config.inputs == learning::VolumeInputs::kDetectionRgb ? dataset::kRgb
                           : config.inputs == learning::VolumeInputs::kDetectionDepth
                               ? dataset::kDepth
                               : 0u;
  for (int i = 0; i < n; ++i) {
    const cv::Mat det = dataset::ReadDetection(reader.dir(), detections, i);
    sensors::Frame f;
    if (streams != 0) f = reader.ReadFrame(i, streams);
    s.input.push_back(learning::MakeVolumeInput(config.inputs, config.input_size_px, roi, det,
                                                f.rgb, f.depth_mm));
    if (progress) progress(i + 1, n);
  }
  WriteCache(cache, header, s);
  return s;
}

void WriteRmsePlot(const fs::path& png, const std::string& title,
                   const std::vector<RmseBar>& bars) {
  std::vector<RmseBar> left, right;
  for (const RmseBar& b : bars)
    (b.method.rfind("model-based", 0) == 0 ? left : right).push_back(b);
  // The model-based panel is drawn even when empty, so that the figure keeps the paper's shape.
  if (left.empty()) left.push_back({"", std::nan("")});
  double vmax = 10.0;
  for (const RmseBar& b : bars)
    if (std::isfinite(b.rmse_ml)) vmax = std::max(vmax, b.rmse_ml);
  vmax = std::ceil(vmax / 10.0) * 10.0;
  std::vector<std::string> names;
  std::vector<double> values;
  std::vector<cv::Scalar> colours;
  for (const auto* group : {&left, &right}) {
    for (const RmseBar& b : *group) {
      // The left panel's heading says "model-based": its bars say which labels.
      names.push_back(b.method.rfind("model-based-", 0) == 0 ? b.method.substr(12)
                                                             : b.method.substr(0, 20));
      values.push_back(b.rmse_ml);
      cv::Scalar colour(90, 90, 90);
      if (b.method.find("-det") != std::string::npos) colour = cv::Scalar(60, 60, 210);
      if (b.method.find("-rgb") != std::string::npos) colour = cv::Scalar(60, 170, 60);
      if (b.method.find("-depth") != std::string::npos) colour = cv::Scalar(200, 110, 40);
      if (b.method == ToString(estimation::EstimatorKind::kModelBasedThermal))
        colour = cv::Scalar(40, 120, 230);
      if (b.method == ToString(estimation::EstimatorKind::kModelBasedDetector))
        colour = cv::Scalar(140, 60, 140);
      colours.push_back(colour);
    }
  }
  PlotOptions options;
  options.width_px = 1000;
  options.height_px = 460;
  options.left_px = 60;
  options.bottom_px = 110;
  options.legend = LegendPlace::kNone;
  options.bar_width = 2.0 / 3.0;
  options.bar_value_decimals = 1;
  options.category_labels = CategoryLabels::kUpward;
  Plot plot(title, options);
  plot.SetCategories(names);
  plot.SetYAxis({"RMSE (ml)", 0.0, vmax, vmax / 5, 0});
  const int n_left = static_cast<int>(left.size());
  plot.AddCategoryGroup("model-based", 0, n_left);
  if (!right.empty()) plot.AddCategoryGroup("model-free", n_left, static_cast<int>(right.size()));
  plot.AddBars(std::move(values), std::move(colours));
  plot.Write(png);
}

}  // namespace decant::eval
