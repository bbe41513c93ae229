#include "decant/dataset/label_layer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"

namespace decant::dataset {
namespace fs = std::filesystem;
namespace {

// The RGB camera's size from meta.json, or an empty size when it cannot be read (a layer is
// also opened on broken sequences, to list them).
// The largest volume a scale anchor may hold: no pour Decant runs comes near it.
constexpr double kMaxAnchorMl = 10000.0;

cv::Size RgbSize(const fs::path& sequence) {
  try {
    const nlohmann::json meta = ReadJsonFile(sequence / "meta.json", "sequence meta");
    const JsonFields rgb = JsonFields(meta, "sequence meta").Object("cameras").Object("rgb");
    return {rgb.Integer("width"), rgb.Integer("height")};
  } catch (const InputError&) {
    return {};
  }
}

void WriteMask(const fs::path& file, const cv::Mat& mask) {
  // A mask WriteLabel refuses leaves no folder behind.
  if (!mask.empty() && mask.type() == CV_8UC1) fs::create_directories(file.parent_path());
  WriteLabel(file, mask);
}

std::vector<int> FramesIn(const fs::path& dir) {
  std::vector<int> frames;
  if (!fs::is_directory(dir)) return frames;
  for (const auto& e : fs::directory_iterator(dir)) {
    const auto name = e.path().filename().string();
    if (e.path().extension() != ".png" || name.size() != 10) continue;
    try {
      frames.push_back(std::stoi(name.substr(0, 6)));
    } catch (const std::exception&) {
    }
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

std::string NowIso() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

}  // namespace

void WriteLabel(const fs::path& file, const cv::Mat& mask) {
  if (mask.empty() || mask.type() != CV_8UC1)
    throw InputError("label for '" + file.string() + "': expected a CV_8UC1 mask");
  // With no level given, OpenCV deflates at level 1 with run-length matching (the recordings' own
  // setting, README: levers).
  sensors::WriteImage(file, mask != 0, {cv::IMWRITE_PNG_BILEVEL, 1});
}

cv::Mat ReadLabel(const fs::path& file, cv::Size expected) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return {};
  const cv::Mat m = sensors::ReadImage(file, cv::IMREAD_UNCHANGED, "label");
  if (m.type() != CV_8UC1) {
    throw InputError("label '" + file.string() + "': " + std::to_string(m.elemSize1() * 8) +
                     "-bit, " + std::to_string(m.channels()) +
                     " channel(s); expected an 8-bit single-channel PNG (0 or 255)");
  }
  if (!expected.empty() && m.size() != expected) {
    throw InputError("label '" + file.string() + "': " + std::to_string(m.cols) + "x" +
                     std::to_string(m.rows) + "; expected " + std::to_string(expected.width) + "x" +
                     std::to_string(expected.height) + " (the RGB camera's size)");
  }
  return m;
}

LabelLayer::LabelLayer(fs::path sequence)
    : sequence_(std::move(sequence)), dir_(sequence_ / "labels_edited") {
  if (!fs::is_directory(sequence_))
    throw InputError("sequence '" + sequence_.string() + "': not a directory");
  label_size_ = RgbSize(sequence_);
}

cv::Mat LabelLayer::Original(int frame) const {
  return ReadLabel(sequence_ / "labels" / FrameFileName(frame), label_size_);
}

cv::Mat LabelLayer::Effective(int frame) const {
  cv::Mat edited = ReadLabel(dir_ / FrameFileName(frame), label_size_);
  return edited.empty() ? Original(frame) : edited;
}

bool LabelLayer::IsEdited(int frame) const {
  return fs::exists(dir_ / FrameFileName(frame));
}

std::vector<int> LabelLayer::EditedFrames() const {
  return FramesIn(dir_);
}

void LabelLayer::RequireSequence() const {
  // A sequence deleted or moved while it is open gets no ghost folder of corrections.
  if (!fs::is_regular_file(sequence_ / "meta.json"))
    throw InputError("sequence '" + sequence_.string() +
                     "' is gone (deleted or moved while open): nothing was written");
}

void LabelLayer::Save(int frame, const cv::Mat& mask, const std::string& what) {
  RequireSequence();
  WriteMask(dir_ / FrameFileName(frame), mask);
  std::ofstream log(dir_ / "edits.jsonl", std::ios::app);
  log << nlohmann::json{{"when", NowIso()}, {"frame", frame}, {"what", what}}.dump() << "\n";
  if (!log) throw InputError("label layer '" + dir_.string() + "': cannot write edits.jsonl");
  DropAutosave(frame);
}

void LabelLayer::Autosave(int frame, const cv::Mat& mask) const {
  RequireSequence();
  WriteMask(dir_ / "autosave" / FrameFileName(frame), mask);
}

std::vector<int> LabelLayer::AutosavedFrames() const {
  return FramesIn(dir_ / "autosave");
}

cv::Mat LabelLayer::Autosaved(int frame) const {
  return ReadLabel(dir_ / "autosave" / FrameFileName(frame), label_size_);
}

void LabelLayer::DropAutosave(int frame) const {
  std::error_code ec;
  fs::remove(dir_ / "autosave" / FrameFileName(frame), ec);
}

std::map<int, double> LabelLayer::ScaleAnchors() const {
  std::map<int, double> anchors;
  const fs::path file = dir_ / "scale_anchors.csv";
  std::ifstream in(file);
  if (!in) return anchors;
  std::string line;
  std::getline(in, line);  // header
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    std::istringstream cells(line);
    std::string frame, ml;
    std::getline(cells, frame, ',');
    std::getline(cells, ml, ',');
    try {
      const int f = std::stoi(frame);
      const double v = std::stod(ml);
      if (f < 0 || !std::isfinite(v) || v < 0.0 || v > kMaxAnchorMl)
        throw std::invalid_argument("range");
      anchors[f] = v;
    } catch (const std::exception&) {
      throw InputError("'" + file.string() + "' row " + std::to_string(row) + ": expected " +
                       "index,scale_ml with a frame >= 0 and a volume in [0, 10000] ml, got '" +
                       line + "'");
    }
  }
  return anchors;
}

void LabelLayer::SaveScaleAnchors(const std::map<int, double>& anchors, const std::string& what) {
  std::ostringstream csv;
  csv.precision(10);
  csv << "index,scale_ml\n";
  for (const auto& [frame, ml] : anchors) {
    if (frame < 0 || !std::isfinite(ml) || ml < 0.0 || ml > kMaxAnchorMl) {
      throw InputError("scale anchor at frame " + std::to_string(frame) + ": " +
                       std::to_string(ml) + " ml is not a volume");
    }
    csv << frame << "," << ml << "\n";
  }
  RequireSequence();
  fs::create_directories(dir_);
  WriteFileAtomically(dir_ / "scale_anchors.csv", csv.str());
  std::ofstream log(dir_ / "edits.jsonl", std::ios::app);
  log << nlohmann::json{{"when", NowIso()}, {"scale_anchors", anchors.size()}, {"what", what}}
             .dump()
      << "\n";
  if (!log) throw InputError("label layer '" + dir_.string() + "': cannot write edits.jsonl");
}

std::map<int, double> EffectiveScaleReadings(const SequenceReader& reader) {
  std::map<int, double> readings;
  for (const auto& r : reader.records()) {
    if (r.scale_ml) readings[r.index] = *r.scale_ml;
  }
  for (const auto& [frame, ml] : LabelLayer(reader.dir()).ScaleAnchors()) {
    if (frame < reader.frame_count()) readings[frame] = ml;
  }
  return readings;
}

}  // namespace decant::dataset
