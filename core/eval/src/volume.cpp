#include "decant/eval/volume.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/dataset/sequence.h"
#include "decant/estimation/estimator.h"
#include "decant/eval/detection.h"
#include "decant/sensors/image_file.h"
#include "png.h"

namespace decant::eval {
namespace fs = std::filesystem;

namespace {

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string Signature(const fs::path& seq, const std::string& detections) {
  Fnv1a h;
  for (const std::string& file :
       {std::string("meta.json"), std::string("frames.csv"), std::string("groundtruth.csv"),
        "detections/" + detections + "/detections.json"}) {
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
  const fs::path dir = reader.dir() / "detections" / detections;
  if (!fs::is_regular_file(dir / "detections.json"))
    throw InputError("sequence '" + reader.dir().string() + "': no detections by '" + detections +
                     "' (run `decant-cli detect " + reader.dir().string() + " --model " +
                     detections + "` first)");
  const std::vector<double> volume = ReadGroundTruthVolumes(reader.dir());
  const int n = reader.frame_count();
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
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", i);
    const cv::Mat det = sensors::ReadImage(dir / name, cv::IMREAD_GRAYSCALE, "detection");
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
  const int W = 1000, H = 460, T = 50, B = 110, L = 60, gap = 40;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<RmseBar> left, right;
  for (const RmseBar& b : bars)
    (b.method.rfind("model-based", 0) == 0 ? left : right).push_back(b);
  double vmax = 10.0;
  for (const RmseBar& b : bars)
    if (std::isfinite(b.rmse_ml)) vmax = std::max(vmax, b.rmse_ml);
  vmax = std::ceil(vmax / 10.0) * 10.0;
  const int plot_w = W - L - 20 - gap;
  const int n = static_cast<int>(std::max<std::size_t>(1, left.size()) + right.size());
  const int slot = plot_w / std::max(1, n);
  const int left_w = slot * static_cast<int>(std::max<std::size_t>(1, left.size()));
  auto y_of = [&](double v) { return H - B - static_cast<int>((H - T - B) * v / vmax); };
  auto panel = [&](int x0, int width, const std::vector<RmseBar>& group, const char* label) {
    for (double v = 0; v <= vmax + 1e-9; v += vmax / 5) {
      cv::line(img, {x0, y_of(v)}, {x0 + width, y_of(v)}, cv::Scalar(225, 225, 225), 1);
      cv::putText(img, std::to_string(static_cast<int>(std::lround(v))), {x0 - 35, y_of(v) + 5},
                  cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    }
    cv::rectangle(img, {x0, y_of(vmax)}, {x0 + width, y_of(0)}, cv::Scalar(120, 120, 120), 1);
    cv::putText(img, label, {x0 + 5, T - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    for (std::size_t i = 0; i < group.size(); ++i) {
      const RmseBar& b = group[i];
      cv::Scalar colour(90, 90, 90);
      if (b.method.find("-det") != std::string::npos) colour = cv::Scalar(60, 60, 210);
      if (b.method.find("-rgb") != std::string::npos) colour = cv::Scalar(60, 170, 60);
      if (b.method.find("-depth") != std::string::npos) colour = cv::Scalar(200, 110, 40);
      if (b.method == ToString(estimation::EstimatorKind::kModelBasedThermal))
        colour = cv::Scalar(40, 120, 230);
      if (b.method == ToString(estimation::EstimatorKind::kModelBasedDetector))
        colour = cv::Scalar(140, 60, 140);
      const int x = x0 + static_cast<int>(i) * slot + slot / 6;
      if (std::isfinite(b.rmse_ml)) {
        cv::rectangle(img, {x, y_of(b.rmse_ml)}, {x + slot * 2 / 3, y_of(0)}, colour, cv::FILLED);
        char v[32];
        std::snprintf(v, sizeof v, "%.1f", b.rmse_ml);
        cv::putText(img, v, {x, y_of(b.rmse_ml) - 5}, cv::FONT_HERSHEY_SIMPLEX, 0.42,
                    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      }
      // The name, turned to read upwards below the axis.
      cv::Mat text(20, B - 10, CV_8UC3, cv::Scalar(255, 255, 255));
      // The left panel's title says "model-based": its bars say which labels.
      const std::string label =
          b.method.rfind("model-based-", 0) == 0 ? b.method.substr(12) : b.method.substr(0, 20);
      cv::putText(text, label, {2, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA);
      cv::Mat turned;
      cv::rotate(text, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
      const cv::Rect at(x + slot / 3 - 10, y_of(0) + 5, turned.cols, turned.rows);
      if ((at & cv::Rect(0, 0, W, H)) == at) turned.copyTo(img(at));
    }
  };
  panel(L, left_w, left, "model-based");
  panel(L + left_w + gap, plot_w - left_w, right, "model-free");
  cv::putText(img, title, {L, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "RMSE (ml)", {5, T + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  WritePng(png, img);
}

}  // namespace decant::eval
