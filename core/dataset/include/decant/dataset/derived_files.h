// The files that later stages add to a sequence, beside what SequenceWriter records (sequence.h
// lists every file of a sequence with its columns). Each has one writer and one reader here, so
// that a column is named in one place and every reader (engine, eval, GUI, tests) takes it the
// same way:
//   control.csv            ControlLogWriter, ReadControlLog       the engine, once a control tick
//   estimates/<name>.csv   EstimatesWriter, WriteEstimates,       a volume estimate per frame, live
//                          ReadEstimates                          ("<method>-live") or offline
//   groundtruth.csv        WriteGroundTruth, ReadGroundTruth      the Viterbi ground truth
//   labels/labels.json     WriteLabelsProvenance,                 how labels/NNNNNN.png were made
//                          ReadLabelsProvenance
//   detections/<model>/    DetectionsWriter, ReadDetection,       a colour detector's P(liquid)
//                          ReadDetectionsProvenance               per frame, and how it was made
// The readers take columns by their header's names, so a file with more columns (written by a
// later version) reads, and one without a column a reader needs is refused naming the column. A
// last row without its newline (a writer killed mid-line) is dropped; any other malformed row
// throws InputError naming the file, the line and the cell.
#pragma once

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

namespace decant::dataset {

std::filesystem::path ControlLogPath(const std::filesystem::path& sequence);
// estimates/<name>.csv; `name` is a method ("model-based-thermal") or a live one ("...-live").
std::filesystem::path EstimatesPath(const std::filesystem::path& sequence, const std::string& name);
std::filesystem::path GroundTruthPath(const std::filesystem::path& sequence);
std::filesystem::path LabelsDir(const std::filesystem::path& sequence);  // labels/
std::filesystem::path LabelsProvenancePath(const std::filesystem::path& sequence);

// One row of control.csv: what the control loop saw and did in one tick. Ticks run on when
// frames stop coming, so `frame` repeats (and is -1 before the first frame).
struct ControlRow {
  int frame = -1;            // the latest recorded frame
  double time_s = 0.0;       // since the pour began, on the loop's clock
  bool has_frame = false;    // a frame arrived in this tick
  std::string phase;         // control::ToString(ControllerPhase): "pre-tilt", "pouring", ...
  double target_ml = 0.0;    // the pour's target
  double estimate_ml = 0.0;  // the volume the controller steered by
  double spread_ml = 0.0;    // the estimate's spread
  bool valid = false;        // the estimate could be trusted
  bool skipped = false;      // the frame's observation was skipped (no reading)
  double tilt_rad = 0.0;     // the wrist's measured angle
  double command_rad_s = 0.0;
  double error_ml = 0.0;  // target minus estimate
  double estimate_rate_ml_s = 0.0;
  double predicted_ml = 0.0;  // where the volume will be once the stream stops
  std::string stop_reason;    // empty until the controller stops; ',' and '\n' become ';'
  double filter_ml = 0.0;     // the filter's mean
};

// A CSV written a line at a time, each flushed, so that a writer killed at any moment leaves
// every row before it: what ControlLogWriter and EstimatesWriter write through.
class CsvRowWriter {
 public:
  // Creates (replaces) the file and writes `header`; throws InputError naming the file.
  CsvRowWriter(std::filesystem::path path, const std::string& header);
  ~CsvRowWriter();
  CsvRowWriter(const CsvRowWriter&) = delete;
  CsvRowWriter& operator=(const CsvRowWriter&) = delete;
  void Append(const std::string& line);  // with its newline; throws InputError (disk full)
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

// Writes control.csv row by row, each flushed, so a pour killed at any moment leaves every tick
// before it.
class ControlLogWriter {
 public:
  // Creates (replaces) the file and writes its header; throws InputError naming it.
  explicit ControlLogWriter(const std::filesystem::path& sequence);
  void Append(const ControlRow& row);

 private:
  CsvRowWriter file_;
};

// Needs the columns frame, time_s, phase, target_ml and estimate_ml; the others read as their
// defaults when a file lacks them. Throws InputError when the file is missing ("not a pour
// recording?"), empty or malformed.
std::vector<ControlRow> ReadControlLog(const std::filesystem::path& sequence);

// One row of an estimates file: the filter's estimate after frame `index`.
struct EstimateRow {
  int index = 0;
  double time_s = 0.0;
  double estimate_ml = 0.0;  // the posterior's median
  double spread_ml = 0.0;
  bool skipped = false;  // the frame gave no observation
};

// For the engine: row by row, each flushed.
class EstimatesWriter {
 public:
  // Creates estimates/ and the file (replacing it); throws InputError naming the file.
  EstimatesWriter(const std::filesystem::path& sequence, const std::string& name);
  void Append(const EstimateRow& row);
  const std::filesystem::path& path() const { return file_.path(); }

 private:
  CsvRowWriter file_;
};

// For offline estimators: the whole file at once, atomically. Returns its path.
std::filesystem::path WriteEstimates(const std::filesystem::path& sequence, const std::string& name,
                                     const std::vector<EstimateRow>& rows);
// Needs index, time_s and estimate_ml. Throws InputError naming the file.
std::vector<EstimateRow> ReadEstimates(const std::filesystem::path& file);
// ReadEstimates' estimate_ml column, one per frame.
std::vector<double> ReadEstimatedVolumes(const std::filesystem::path& file);
// The estimates files of a sequence by name (the file's stem), in name order; none when it has
// no estimates/ folder.
std::vector<std::string> EstimateNames(const std::filesystem::path& sequence);

// One row of groundtruth.csv.
struct GroundTruthRow {
  int index = 0;
  double time_s = 0.0;
  double viterbi_ml = 0.0;  // the thermal labels' Viterbi path
  double volume_ml = 0.0;   // corrected against the scale: what training and evaluation take
};

void WriteGroundTruth(const std::filesystem::path& sequence,
                      const std::vector<GroundTruthRow>& rows);
// Needs index and volume_ml, and a finite volume in every row. Throws InputError naming the file
// ("run `decant-cli groundtruth` first" when it is missing).
std::vector<GroundTruthRow> ReadGroundTruth(const std::filesystem::path& sequence);
// ReadGroundTruth's volume_ml column, one per frame.
std::vector<double> ReadGroundTruthVolumes(const std::filesystem::path& sequence);

// labels/labels.json: how the thermal labels in labels/ were made.
struct LabelsProvenance {
  std::string method;  // "thermal adaptive threshold", or "..., live (the engine's detector)"
  double fraction = 0.0;
  double offset_c = 0.0;
  double min_contrast_c = 0.0;
  std::optional<int> stream_filter_px;  // live labels only
  // The registration: a calibration file, or perception::kCameraGeometryRegistration and what
  // it used. Empty in files that predate it.
  std::string calibration;
  std::string region;         // where labels were made: "located container", ...
  std::optional<int> frames;  // offline labels only: how many frames were labelled

  nlohmann::json ToJson() const;
  // Fields a file lacks keep their defaults; a field of the wrong type throws InputError.
  static LabelsProvenance FromJson(const nlohmann::json& j, const std::string& where);
};

// Into `labels_dir`: the sequence's LabelsDir, or a staged folder that will replace it whole.
void WriteLabelsProvenance(const std::filesystem::path& labels_dir, const LabelsProvenance& p);
// nullopt when the sequence has no labels.json; throws InputError when it does not read.
std::optional<LabelsProvenance> ReadLabelsProvenance(const std::filesystem::path& sequence);

// detections/<model>/: a colour detector's P(liquid) for every frame, NNNNNN.png (8-bit, P × 255),
// and detections.json, written last: a folder without it is a run that did not finish, which
// the readers below do not take.
std::filesystem::path DetectionsDir(const std::filesystem::path& sequence,
                                    const std::string& model);
std::filesystem::path DetectionsProvenancePath(const std::filesystem::path& sequence,
                                               const std::string& model);

inline constexpr const char* kDetectionsEncoding = "P(liquid) x 255, 8-bit PNG";

struct DetectionsProvenance {
  std::string model;          // the folder's name: the model's name or its directory's
  nlohmann::json model_info;  // what the network's model.json says of itself
  cv::Rect roi;               // where in the colour image the network looked
  int frames = 0;             // every frame of the sequence
  double ms_per_frame = 0.0;  // the network alone, crop and resize included
  std::string encoding = kDetectionsEncoding;

  nlohmann::json ToJson() const;
  // Fields a file lacks keep their defaults; a field of the wrong type throws InputError.
  static DetectionsProvenance FromJson(const nlohmann::json& j, const std::string& where);
};

class DetectionsWriter {
 public:
  // Creates detections/<model>/ and removes its detections.json, so that the folder reads as
  // unfinished until Finish. Throws InputError naming the folder.
  DetectionsWriter(const std::filesystem::path& sequence, std::string model);
  // Frame `index`'s P(liquid) × 255 (CV_8UC1), written atomically. Frames come in order 0, 1, 2, …
  void Write(int index, const cv::Mat& probability8);
  // Writes detections.json; `p`'s model and frames are the writer's.
  void Finish(DetectionsProvenance p);
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::string model_;
  int frames_ = 0;
};

// Whether the sequence has finished detections by `model`.
bool HasDetections(const std::filesystem::path& sequence, const std::string& model);
// The models with finished detections, in name order; none without a detections/ folder.
std::vector<std::string> DetectionNames(const std::filesystem::path& sequence);
// Frame `index`'s P(liquid) × 255 (CV_8UC1). Throws InputError naming the file when it is
// missing or does not read.
cv::Mat ReadDetection(const std::filesystem::path& sequence, const std::string& model, int index);
// Throws InputError when the run did not finish ("run `decant-cli detect` …") or the file does
// not read.
DetectionsProvenance ReadDetectionsProvenance(const std::filesystem::path& sequence,
                                              const std::string& model);

}  // namespace decant::dataset
