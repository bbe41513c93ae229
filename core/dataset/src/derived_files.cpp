#include "decant/dataset/derived_files.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "decant/base/csv.h"
#include "decant/base/error.h"
#include "decant/base/json_file.h"
#include "decant/base/number_format.h"
#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"

namespace decant::dataset {
namespace fs = std::filesystem;

namespace {

constexpr const char* kControlHeader =
    "frame,time_s,has_frame,phase,target_ml,estimate_ml,spread_ml,valid,skipped,tilt_rad,"
    "command_rad_s,error_ml,estimate_rate_ml_s,predicted_ml,stop_reason,filter_ml\n";
constexpr const char* kEstimatesHeader = "index,time_s,estimate_ml,spread_ml,skipped\n";
constexpr const char* kGroundTruthHeader = "index,time_s,viterbi_ml,volume_ml\n";

// A CSV of Decant's read by its header's names, row by row, with errors that say where.
class CsvReader {
 public:
  CsvReader(fs::path path, const std::string& missing_hint,
            std::initializer_list<const char*> needed)
      : path_(std::move(path)), in_(path_) {
    if (!in_) throw InputError("'" + path_.string() + "': cannot read" + missing_hint);
    std::string line;
    if (!std::getline(in_, line)) throw InputError("'" + path_.string() + "': empty");
    header_ = SplitCsvRow(line);
    for (std::size_t i = 0; i < header_.size(); ++i)
      column_[header_[i]] = i;
    for (const char* name : needed) {
      if (!column_.count(name))
        throw InputError("'" + path_.string() + "': no column '" + name + "' in the header");
    }
  }

  // The next complete row; false at the end. A last line without its newline is a row the
  // writer did not finish (every Decant writer ends its rows with one), however many cells it
  // has: cut inside its last cell, it would read as another number.
  bool Next() {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_;
      if (in_.eof()) return false;
      if (line.empty() && in_.peek() == EOF) return false;
      if (line.empty()) throw InputError(Where() + ": an empty row");
      cells_ = SplitCsvRow(line);
      if (cells_.size() >= header_.size()) return true;
      if (in_.peek() == EOF) return false;
      throw InputError(Where() + ": " + std::to_string(cells_.size()) + " cells; expected " +
                       std::to_string(header_.size()));
    }
    return false;
  }

  bool Has(const std::string& name) const { return column_.count(name) > 0; }
  const std::string& Text(const std::string& name) const { return cells_[column_.at(name)]; }

  // "nan" and "inf" read as themselves (Decant writes them, number_format.h); anything else that
  // is not a whole number is refused.
  double Number(const std::string& name) const {
    const std::string& text = Text(name);
    try {
      std::size_t used = 0;
      const double v = std::stod(text, &used);
      if (used == text.size()) return v;
    } catch (const std::exception&) {
    }
    throw InputError(Where() + ", " + name + " '" + text + "': expected a number");
  }
  double Number(const std::string& name, double fallback) const {
    return Has(name) ? Number(name) : fallback;
  }
  int Index(const std::string& name, int lowest) const {
    const double v = Number(name);
    // Checked before narrowing: indices are whole numbers that fit an int.
    if (!(v == std::floor(v) && v >= lowest && v <= 1e9))
      throw InputError(Where() + ", " + name + " '" + Text(name) + "': expected a frame index");
    return static_cast<int>(v);
  }
  // A file of one row per frame: its index column counts 0, 1, 2, ... so that row i is frame i.
  int NextIndex(int expected) const {
    const int index = Index("index", 0);
    if (index != expected)
      throw InputError(Where() + ", index " + std::to_string(index) + ": expected " +
                       std::to_string(expected) + " (one row per frame, in order)");
    return index;
  }
  bool Flag(const std::string& name) const {
    if (!Has(name)) return false;
    const std::string& text = Text(name);
    if (text == "0" || text.empty()) return false;
    if (text == "1") return true;
    throw InputError(Where() + ", " + name + " '" + text + "': expected 0 or 1");
  }
  std::string Where() const { return "'" + path_.string() + "' line " + std::to_string(line_); }

 private:
  fs::path path_;
  std::ifstream in_;
  std::vector<std::string> header_;
  std::map<std::string, std::size_t> column_;
  std::vector<std::string> cells_;
  int line_ = 1;
};

std::string EstimateLine(const EstimateRow& r) {
  return std::to_string(r.index) + "," + Shortest(r.time_s) + "," + Shortest(r.estimate_ml) + "," +
         Shortest(r.spread_ml) + "," + (r.skipped ? "1" : "0") + "\n";
}

}  // namespace

fs::path ControlLogPath(const fs::path& sequence) {
  return sequence / "control.csv";
}
fs::path EstimatesPath(const fs::path& sequence, const std::string& name) {
  return sequence / "estimates" / (name + ".csv");
}
fs::path GroundTruthPath(const fs::path& sequence) {
  return sequence / "groundtruth.csv";
}
fs::path LabelsDir(const fs::path& sequence) {
  return sequence / "labels";
}
fs::path LabelsProvenancePath(const fs::path& sequence) {
  return LabelsDir(sequence) / "labels.json";
}

CsvRowWriter::CsvRowWriter(fs::path path, const std::string& header)
    : path_(std::move(path)), file_(std::fopen(path_.c_str(), "w")) {
  if (file_ == nullptr)
    throw InputError("'" + path_.string() + "': cannot write (" + WriteErrorText(errno) + ")");
  Append(header);
}

CsvRowWriter::~CsvRowWriter() {
  if (file_) std::fclose(file_);
}

void CsvRowWriter::Append(const std::string& line) {
  if (std::fputs(line.c_str(), file_) < 0 || std::fflush(file_) != 0)
    throw InputError("'" + path_.string() + "': cannot write (" + WriteErrorText(errno) + ")");
}

ControlLogWriter::ControlLogWriter(const fs::path& sequence)
    : file_(ControlLogPath(sequence), kControlHeader) {}

void ControlLogWriter::Append(const ControlRow& r) {
  std::string reason = r.stop_reason;
  std::replace_if(
      reason.begin(), reason.end(), [](char c) { return c == ',' || c == '\n'; }, ';');
  // For people as much as for readers: a set number of decimals (number_format.h).
  const std::string line =
      std::to_string(r.frame) + "," + Fixed(r.time_s, 4) + "," + (r.has_frame ? "1" : "0") + "," +
      r.phase + "," + Fixed(r.target_ml, 2) + "," + Fixed(r.estimate_ml, 2) + "," +
      Fixed(r.spread_ml, 2) + "," + (r.valid ? "1" : "0") + "," + (r.skipped ? "1" : "0") + "," +
      Fixed(r.tilt_rad, 5) + "," + Fixed(r.command_rad_s, 5) + "," + Fixed(r.error_ml, 2) + "," +
      Fixed(r.estimate_rate_ml_s, 3) + "," + Fixed(r.predicted_ml, 2) + "," + reason + "," +
      Fixed(r.filter_ml, 2) + "\n";
  file_.Append(line);
}

std::vector<ControlRow> ReadControlLog(const fs::path& sequence) {
  CsvReader csv(ControlLogPath(sequence), " (not a pour recording?)",
                {"frame", "time_s", "phase", "target_ml", "estimate_ml"});
  std::vector<ControlRow> rows;
  while (csv.Next()) {
    ControlRow r;
    r.frame = csv.Index("frame", -1);
    r.time_s = csv.Number("time_s");
    r.has_frame = csv.Flag("has_frame");
    r.phase = csv.Text("phase");
    r.target_ml = csv.Number("target_ml");
    r.estimate_ml = csv.Number("estimate_ml");
    r.spread_ml = csv.Number("spread_ml", 0.0);
    r.valid = csv.Flag("valid");
    r.skipped = csv.Flag("skipped");
    r.tilt_rad = csv.Number("tilt_rad", 0.0);
    r.command_rad_s = csv.Number("command_rad_s", 0.0);
    r.error_ml = csv.Number("error_ml", 0.0);
    r.estimate_rate_ml_s = csv.Number("estimate_rate_ml_s", 0.0);
    r.predicted_ml = csv.Number("predicted_ml", 0.0);
    if (csv.Has("stop_reason")) r.stop_reason = csv.Text("stop_reason");
    r.filter_ml = csv.Number("filter_ml", 0.0);
    rows.push_back(std::move(r));
  }
  return rows;
}

namespace {
// estimates/ made first: the writer's file lies in it.
fs::path InEstimatesDir(const fs::path& sequence, const std::string& name) {
  const fs::path path = EstimatesPath(sequence, name);
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  return path;
}
}  // namespace

EstimatesWriter::EstimatesWriter(const fs::path& sequence, const std::string& name)
    : file_(InEstimatesDir(sequence, name), kEstimatesHeader) {}

void EstimatesWriter::Append(const EstimateRow& row) {
  file_.Append(EstimateLine(row));
}

fs::path WriteEstimates(const fs::path& sequence, const std::string& name,
                        const std::vector<EstimateRow>& rows) {
  const fs::path path = EstimatesPath(sequence, name);
  fs::create_directories(path.parent_path());
  std::string text = kEstimatesHeader;
  for (const EstimateRow& r : rows)
    text += EstimateLine(r);
  WriteFileAtomically(path, text);
  return path;
}

std::vector<EstimateRow> ReadEstimates(const fs::path& file) {
  CsvReader csv(file, "", {"index", "time_s", "estimate_ml"});
  std::vector<EstimateRow> rows;
  while (csv.Next()) {
    EstimateRow r;
    r.index = csv.NextIndex(static_cast<int>(rows.size()));
    r.time_s = csv.Number("time_s");
    r.estimate_ml = csv.Number("estimate_ml");
    r.spread_ml = csv.Number("spread_ml", 0.0);
    r.skipped = csv.Flag("skipped");
    rows.push_back(r);
  }
  return rows;
}

std::vector<double> ReadEstimatedVolumes(const fs::path& file) {
  std::vector<double> ml;
  for (const EstimateRow& r : ReadEstimates(file))
    ml.push_back(r.estimate_ml);
  return ml;
}

std::vector<std::string> EstimateNames(const fs::path& sequence) {
  std::vector<std::string> names;
  std::error_code ec;
  if (!fs::is_directory(sequence / "estimates", ec)) return names;
  for (const auto& e : fs::directory_iterator(sequence / "estimates", ec)) {
    if (e.path().extension() == ".csv" && e.is_regular_file(ec))
      names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

void WriteGroundTruth(const fs::path& sequence, const std::vector<GroundTruthRow>& rows) {
  std::string text = kGroundTruthHeader;
  for (const GroundTruthRow& r : rows) {
    text += std::to_string(r.index) + "," + Shortest(r.time_s) + "," + Shortest(r.viterbi_ml) +
            "," + Shortest(r.volume_ml) + "\n";
  }
  WriteFileAtomically(GroundTruthPath(sequence), text);
}

std::vector<GroundTruthRow> ReadGroundTruth(const fs::path& sequence) {
  CsvReader csv(GroundTruthPath(sequence), " (run `decant-cli groundtruth` first)",
                {"index", "volume_ml"});
  std::vector<GroundTruthRow> rows;
  while (csv.Next()) {
    GroundTruthRow r;
    r.index = csv.NextIndex(static_cast<int>(rows.size()));
    r.time_s = csv.Number("time_s", 0.0);
    r.viterbi_ml = csv.Number("viterbi_ml", NAN);
    r.volume_ml = csv.Number("volume_ml");
    if (!std::isfinite(r.volume_ml))
      throw InputError(csv.Where() + ", volume_ml '" + csv.Text("volume_ml") +
                       "': expected a volume (ml)");
    rows.push_back(r);
  }
  return rows;
}

std::vector<double> ReadGroundTruthVolumes(const fs::path& sequence) {
  std::vector<double> volumes;
  for (const GroundTruthRow& r : ReadGroundTruth(sequence))
    volumes.push_back(r.volume_ml);
  return volumes;
}

nlohmann::json LabelsProvenance::ToJson() const {
  nlohmann::json j = {{"method", method},           {"fraction", fraction},
                      {"offset_c", offset_c},       {"min_contrast_c", min_contrast_c},
                      {"calibration", calibration}, {"region", region}};
  if (stream_filter_px) j["stream_filter_px"] = *stream_filter_px;
  if (frames) j["frames"] = *frames;
  return j;
}

namespace {
// The provenance files' optional fields: one a file lacks keeps its default, one of the wrong
// type is refused naming it.
class ProvenanceFields {
 public:
  ProvenanceFields(const nlohmann::json& j, const std::string& where) : j_(j), where_(where) {
    if (!j.is_object()) throw InputError(where + ": expected a JSON object");
  }
  void Text(const char* key, std::string* out) const {
    if (const auto* v = Get(key, &nlohmann::json::is_string, "a string"))
      *out = v->get<std::string>();
  }
  void Number(const char* key, double* out) const {
    if (const auto* v = Get(key, &nlohmann::json::is_number, "a number")) *out = v->get<double>();
  }
  template <typename Int>  // int or std::optional<int>
  void Whole(const char* key, Int* out) const {
    if (const auto* v = Get(key, &nlohmann::json::is_number_integer, "an integer"))
      *out = v->get<int>();
  }
  void Rect(const char* key, cv::Rect* out) const {
    const nlohmann::json* v =
        Get(key, &nlohmann::json::is_array, "[x, y, width, height] in pixels");
    if (!v) return;
    if (v->size() != 4 ||
        !std::all_of(v->begin(), v->end(), [](const auto& x) { return x.is_number_integer(); }))
      Refuse(key, "[x, y, width, height] in pixels");
    *out = cv::Rect((*v)[0].get<int>(), (*v)[1].get<int>(), (*v)[2].get<int>(), (*v)[3].get<int>());
  }
  const nlohmann::json* Raw(const char* key) const { return j_.contains(key) ? &j_[key] : nullptr; }

 private:
  const nlohmann::json* Get(const char* key, bool (nlohmann::json::*is)() const noexcept,
                            const char* what) const {
    const nlohmann::json* v = Raw(key);
    if (v && !(v->*is)()) Refuse(key, what);
    return v;
  }
  [[noreturn]] void Refuse(const char* key, const char* what) const {
    throw InputError(where_ + ": '" + key + "' is not " + what);
  }
  const nlohmann::json& j_;
  const std::string& where_;
};
}  // namespace

LabelsProvenance LabelsProvenance::FromJson(const nlohmann::json& j, const std::string& where) {
  const ProvenanceFields f(j, where);
  LabelsProvenance p;
  f.Text("method", &p.method);
  f.Number("fraction", &p.fraction);
  f.Number("offset_c", &p.offset_c);
  f.Number("min_contrast_c", &p.min_contrast_c);
  f.Whole("stream_filter_px", &p.stream_filter_px);
  f.Text("calibration", &p.calibration);
  f.Text("region", &p.region);
  f.Whole("frames", &p.frames);
  return p;
}

void WriteLabelsProvenance(const fs::path& labels_dir, const LabelsProvenance& p) {
  fs::create_directories(labels_dir);
  WriteFileAtomically(labels_dir / LabelsProvenancePath({}).filename(), p.ToJson().dump(2) + "\n");
}

std::optional<LabelsProvenance> ReadLabelsProvenance(const fs::path& sequence) {
  const fs::path path = LabelsProvenancePath(sequence);
  if (!fs::exists(path)) return std::nullopt;
  return LabelsProvenance::FromJson(ReadJsonFile(path, "labels provenance"),
                                    "labels provenance '" + path.string() + "'");
}

fs::path DetectionsDir(const fs::path& sequence, const std::string& model) {
  return sequence / "detections" / model;
}

fs::path DetectionsProvenancePath(const fs::path& sequence, const std::string& model) {
  return DetectionsDir(sequence, model) / "detections.json";
}

nlohmann::json DetectionsProvenance::ToJson() const {
  return {{"model", model},
          {"model_info", model_info},
          {"roi", {roi.x, roi.y, roi.width, roi.height}},
          {"frames", frames},
          {"encoding", encoding},
          {"ms_per_frame", ms_per_frame}};
}

DetectionsProvenance DetectionsProvenance::FromJson(const nlohmann::json& j,
                                                    const std::string& where) {
  const ProvenanceFields f(j, where);
  DetectionsProvenance p;
  f.Text("model", &p.model);
  if (const nlohmann::json* info = f.Raw("model_info")) p.model_info = *info;
  f.Rect("roi", &p.roi);
  f.Whole("frames", &p.frames);
  f.Number("ms_per_frame", &p.ms_per_frame);
  f.Text("encoding", &p.encoding);
  return p;
}

DetectionsWriter::DetectionsWriter(const fs::path& sequence, std::string model)
    : dir_(DetectionsDir(sequence, model)), model_(std::move(model)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!ec) fs::remove(dir_ / "detections.json", ec);
  if (ec)
    throw InputError("'" + dir_.string() + "': cannot write detections (" + ec.message() + ")");
}

void DetectionsWriter::Write(int index, const cv::Mat& probability8) {
  if (index != frames_)
    throw InputError("'" + dir_.string() + "': frame " + std::to_string(index) + " written after " +
                     std::to_string(frames_) + " frames (expected frame " +
                     std::to_string(frames_) + ")");
  if (probability8.empty() || probability8.type() != CV_8UC1)
    throw InputError("'" + dir_.string() + "': a detection must be 8-bit, one channel");
  sensors::WriteImage(dir_ / FrameFileName(index), probability8);
  ++frames_;
}

void DetectionsWriter::Finish(DetectionsProvenance p) {
  p.model = model_;
  p.frames = frames_;
  WriteFileAtomically(dir_ / "detections.json", p.ToJson().dump(2) + "\n");
}

bool HasDetections(const fs::path& sequence, const std::string& model) {
  return fs::is_regular_file(DetectionsProvenancePath(sequence, model));
}

std::vector<std::string> DetectionNames(const fs::path& sequence) {
  std::vector<std::string> names;
  const fs::path dir = sequence / "detections";
  try {
    if (!fs::exists(dir)) return names;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && HasDetections(sequence, name)) names.push_back(name);
    }
  } catch (const fs::filesystem_error& e) {
    throw InputError("'" + dir.string() + "': cannot list the detections (" + e.code().message() +
                     ")");
  }
  std::sort(names.begin(), names.end());
  return names;
}

cv::Mat ReadDetection(const fs::path& sequence, const std::string& model, int index) {
  return sensors::ReadImage(DetectionsDir(sequence, model) / FrameFileName(index),
                            cv::IMREAD_GRAYSCALE, "detection " + std::to_string(index));
}

DetectionsProvenance ReadDetectionsProvenance(const fs::path& sequence, const std::string& model) {
  const fs::path path = DetectionsProvenancePath(sequence, model);
  if (!fs::is_regular_file(path))
    throw InputError("sequence '" + sequence.string() + "': no detections by '" + model +
                     "' (run `decant-cli detect " + sequence.string() + " --model " + model +
                     "` first)");
  return DetectionsProvenance::FromJson(ReadJsonFile(path, "detections provenance"),
                                        "detections provenance '" + path.string() + "'");
}

}  // namespace decant::dataset
