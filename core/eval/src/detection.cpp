#include "decant/eval/detection.h"

#include <algorithm>
#include <chrono>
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
#include "decant/base/json_file.h"
#include "decant/base/number_format.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/plot.h"
#include "decant/learning/network_detector.h"
#include "png.h"

namespace decant::eval {
namespace fs = std::filesystem;

cv::Rect SequenceRoi(const SequenceContext& context, const perception::RoiOptions& options) {
  if (!context.located().ok())
    throw InputError("sequence '" + context.reader().dir().string() +
                     "': the container was not located (" + context.located().message +
                     "), so the detectors have no region to look at");
  return perception::DetectionRoi(context.located().regions, options);
}

namespace {

std::string FileBytes(const fs::path& path) {
  return ReadWholeFile(path).value_or(std::string());
}

// What the cached crops depend on: the sequence's records and its labels' provenance.
std::string CacheSignature(const fs::path& seq) {
  Fnv1a h;
  for (const char* file :
       {"meta.json", "frames.csv", "labels/labels.json", "labels_edited/edits.jsonl"}) {
    const std::string bytes = FileBytes(seq / file);
    h.Mix(file, std::strlen(file));
    h.Mix(bytes.data(), bytes.size());
  }
  return h.Hex();
}

nlohmann::json CacheHeader(int size_px, const cv::Rect& roi, int frames,
                           const std::string& signature) {
  return {{"format", "decant-detector-cache"},
          {"version", kDetectorCacheVersion},
          {"size_px", size_px},
          {"roi", {roi.x, roi.y, roi.width, roi.height}},
          {"frames", frames},
          {"signature", signature}};
}

// The cached sequence, or nothing when the cache is missing, stale or unreadable.
std::optional<learning::DetectorSequence> ReadCache(const fs::path& path,
                                                    const nlohmann::json& expected) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string line;
  if (!std::getline(in, line)) return std::nullopt;
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
  if (header != expected) return std::nullopt;
  const int n = expected["frames"].get<int>(), size = expected["size_px"].get<int>();
  // One block for the colour crops and one for the labels; each frame is a view into them.
  cv::Mat bgr(n * size, size, CV_8UC3), label(n * size, size, CV_8UC1);
  in.read(reinterpret_cast<char*>(bgr.data), static_cast<std::streamsize>(bgr.total() * 3));
  in.read(reinterpret_cast<char*>(label.data), static_cast<std::streamsize>(label.total()));
  if (!in || in.peek() != std::char_traits<char>::eof()) return std::nullopt;
  learning::DetectorSequence s;
  s.bgr.reserve(n);
  s.label.reserve(n);
  for (int i = 0; i < n; ++i) {
    s.bgr.push_back(bgr.rowRange(i * size, (i + 1) * size));
    s.label.push_back(label.rowRange(i * size, (i + 1) * size));
  }
  return s;
}

void WriteCache(const fs::path& path, const nlohmann::json& header,
                const learning::DetectorSequence& s) {
  std::string bytes = header.dump() + "\n";
  for (const cv::Mat& m : s.bgr)
    bytes.append(reinterpret_cast<const char*>(m.data), m.total() * 3);
  for (const cv::Mat& m : s.label)
    bytes.append(reinterpret_cast<const char*>(m.data), m.total());
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  // A cache that cannot be written (a read-only dataset) only costs the next run the crops.
  try {
    dataset::WriteFileAtomically(path, bytes);
  } catch (const InputError&) {
  }
}

}  // namespace

learning::DetectorSequence LoadDetectorFrames(const SequenceContext& context, int size_px,
                                              const perception::RoiOptions& roi_options,
                                              const std::function<void(int, int)>& progress,
                                              bool* cached) {
  const cv::Rect roi = SequenceRoi(context, roi_options);
  const auto& reader = context.reader();
  const int n = reader.frame_count();
  const fs::path cache_path =
      reader.dir() / "cache" / ("detector-" + std::to_string(size_px) + "px.bin");
  const nlohmann::json header = CacheHeader(size_px, roi, n, CacheSignature(reader.dir()));
  if (auto hit = ReadCache(cache_path, header)) {
    hit->id = reader.dir().filename().string();
    if (progress) progress(n, n);
    if (cached) *cached = true;
    return std::move(*hit);
  }
  if (cached) *cached = false;
  learning::DetectorSequence s;
  s.id = reader.dir().filename().string();
  s.bgr.reserve(n);
  s.label.reserve(n);
  for (int i = 0; i < n; ++i) {
    const sensors::Frame f = reader.ReadFrame(i, dataset::kRgb);
    cv::Mat bgr, label;
    cv::resize(f.rgb(roi), bgr, {size_px, size_px}, 0, 0, cv::INTER_AREA);
    const cv::Mat full = context.Labels(i);
    if (full.size() != f.rgb.size())
      throw InputError("labels of '" + reader.dir().string() + "' frame " + std::to_string(i) +
                       ": " + std::to_string(full.cols) + "x" + std::to_string(full.rows) +
                       "; expected the RGB size " + std::to_string(f.rgb.cols) + "x" +
                       std::to_string(f.rgb.rows));
    // Area-averaged, then half or more liquid is liquid: thin streams stay visible.
    cv::resize(full(roi), label, {size_px, size_px}, 0, 0, cv::INTER_AREA);
    cv::threshold(label, label, 96, 255, cv::THRESH_BINARY);
    s.bgr.push_back(std::move(bgr));
    s.label.push_back(std::move(label));
    if (progress) progress(i + 1, n);
  }
  WriteCache(cache_path, header, s);
  return s;
}

void PrecisionRecall::Add(const cv::Mat& score, const cv::Mat& truth, const cv::Mat& where) {
  if (score.size() != truth.size() || truth.type() != CV_8UC1 ||
      (score.type() != CV_32FC1 && score.type() != CV_8UC1) ||
      (!where.empty() && (where.size() != truth.size() || where.type() != CV_8UC1)))
    throw InputError(
        "precision-recall: score, truth and mask must be the same size (score "
        "CV_32FC1 or CV_8UC1, truth and mask CV_8UC1)");
  cv::Mat levels;
  if (score.type() == CV_32FC1)
    score.convertTo(levels, CV_8UC1, 255.0);
  else
    levels = score;
  for (int y = 0; y < truth.rows; ++y) {
    const unsigned char* l = levels.ptr(y);
    const unsigned char* t = truth.ptr(y);
    const unsigned char* w = where.empty() ? nullptr : where.ptr(y);
    for (int x = 0; x < truth.cols; ++x) {
      if (w && !w[x]) continue;
      (t[x] ? pos_ : neg_)[l[x]]++;
    }
  }
}

long long PrecisionRecall::positives() const {
  long long p = 0;
  for (long long v : pos_)
    p += v;
  return p;
}

void PrecisionRecall::Merge(const PrecisionRecall& other) {
  for (int level = 0; level < 256; ++level) {
    pos_[level] += other.pos_[level];
    neg_[level] += other.neg_[level];
  }
}

std::vector<PrecisionRecall::Point> PrecisionRecall::Curve() const {
  std::vector<Point> curve;
  const long long total = positives();
  long long tp = 0, fp = 0;
  for (int level = 255; level >= 0; --level) {
    if (pos_[level] + neg_[level] == 0) continue;
    tp += pos_[level];
    fp += neg_[level];
    curve.push_back({level / 255.0, static_cast<double>(tp) / (tp + fp),
                     total > 0 ? static_cast<double>(tp) / total : 0.0});
  }
  return curve;
}

std::optional<double> PrecisionRecall::AveragePrecision() const {
  if (positives() == 0) return std::nullopt;
  double ap = 0.0, last_recall = 0.0;
  for (const Point& p : Curve()) {
    ap += (p.recall - last_recall) * p.precision;
    last_recall = p.recall;
  }
  return ap;
}

double PrecisionRecall::IoU(double threshold) const {
  const int cut = static_cast<int>(std::ceil(threshold * 255.0 - 1e-9));
  long long tp = 0, fp = 0, fn = 0;
  for (int level = 0; level < 256; ++level) {
    if (level >= cut) {
      tp += pos_[level];
      fp += neg_[level];
    } else {
      fn += pos_[level];
    }
  }
  const long long u = tp + fp + fn;
  return u == 0 ? 1.0 : static_cast<double>(tp) / u;
}

DetectionStats RunDetector(const SequenceContext& context, learning::DetectorNet& net,
                           const std::string& name, bool write,
                           const perception::RoiOptions& roi_options,
                           const std::function<void(int, int)>& progress) {
  const cv::Rect roi = SequenceRoi(context, roi_options);
  const auto& reader = context.reader();
  DetectionStats stats;
  std::optional<dataset::DetectionsWriter> out;
  if (write) {
    out.emplace(reader.dir(), name);
    stats.dir = out->dir();
  }
  const bool thermal = context.has_labels();
  net.Reset();
  double ms = 0.0;
  for (int i = 0; i < reader.frame_count(); ++i) {
    const sensors::Frame f = reader.ReadFrame(i, dataset::kRgb | dataset::kTruthMask);
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat p = learning::DetectInRoi(net, f.rgb, roi);
    ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    cv::Mat p8;
    p.convertTo(p8, CV_8UC1, 255.0);
    if (out) out->Write(i, p8);
    if (thermal) stats.vs_thermal.Add(p8, context.Labels(i));
    if (!f.truth_mask.empty()) stats.vs_truth.Add(p8, f.truth_mask);
    ++stats.frames;
    if (progress) progress(i + 1, reader.frame_count());
  }
  stats.ms_per_frame = stats.frames > 0 ? ms / stats.frames : 0.0;
  stats.ap_vs_thermal = stats.vs_thermal.AveragePrecision();
  stats.ap_vs_truth = stats.vs_truth.AveragePrecision();
  if (stats.vs_truth.positives() > 0) stats.iou_vs_truth = stats.vs_truth.IoU(0.5);
  if (out) {
    dataset::DetectionsProvenance provenance;
    provenance.model_info = net.info();
    provenance.roi = roi;
    provenance.ms_per_frame = stats.ms_per_frame;
    out->Finish(provenance);
  }
  return stats;
}

PrecisionRecall ThermalAgainstTruth(const SequenceContext& context) {
  PrecisionRecall pr;
  const auto& reader = context.reader();
  for (int i = 0; i < reader.frame_count(); ++i) {
    const sensors::Frame f = reader.ReadFrame(i, dataset::kTruthMask);
    if (f.truth_mask.empty()) continue;
    pr.Add(context.Labels(i), f.truth_mask);
  }
  return pr;
}

void WritePrecisionRecallPlot(
    const fs::path& png, const std::string& title,
    const std::vector<std::pair<std::string, const PrecisionRecall*>>& curves) {
  PlotOptions options;
  options.width_px = 600;
  options.height_px = 560;
  options.right_px = 20;
  options.legend = LegendPlace::kBottomLeft;
  Plot plot(title, options);
  plot.SetXAxis({"recall", 0.0, 1.0, 0.1, 1});
  plot.SetYAxis({"precision", 0.0, 1.0, 0.1, 1});
  for (std::size_t k = 0; k < curves.size(); ++k) {
    // The threshold-0 point (everything called liquid) is the same trivial corner for every
    // curve; without it a binary detector (the thermal labels) is the single point it is.
    auto curve = curves[k].second->Curve();
    if (curve.size() > 1 && curve.back().threshold == 0.0) curve.pop_back();
    std::vector<double> recall, precision;
    for (const PrecisionRecall::Point& p : curve) {
      recall.push_back(p.recall);
      precision.push_back(p.precision);
    }
    const auto ap = curves[k].second->AveragePrecision();
    const std::string name = curves[k].first + " (AP " + Fixed(ap ? *ap : 0.0, 3) + ")";
    const cv::Scalar colour = PaletteColour(static_cast<int>(k));
    if (curve.size() == 1)
      plot.AddPoints(name, std::move(recall), std::move(precision), colour);
    else
      plot.AddLine(name, std::move(recall), std::move(precision), colour);
  }
  plot.Write(png);
}

}  // namespace decant::eval
