// Recorded pours on disk, readable without Decant. This header documents every file of a
// sequence, original and derived, with its columns; the README's "Every file of a sequence"
// repeats it for users.
//
// A sequence is a directory. What a recording writes (SequenceWriter, here):
//   meta.json    format_version, source ("sim" | "robot"), containers, cameras (intrinsics and
//                poses X_WC), thermal scale, initial volume and target (ml), calibration
//                reference, software version, producer (what made it, and for the engine's pours
//                the outcome); in simulation a "truth" object (poses, the simulator's
//                configuration) that only evaluation may read; "sensor_noise" (format 2) and
//                "sensor_noise_runs" (format 3), below.
//   frames.csv   one row per frame: index, time_s, wrist_angle_rad, wrist_velocity_rad_s,
//                scale_ml (empty when no reading), and true_source_ml, true_in_flight_ml,
//                true_target_ml, true_spilled_ml (empty unless simulated).
//   rgb/NNNNNN.png      8-bit colour          depth/NNNNNN.png  16-bit millimetres, 0 = none
//   thermal/NNNNNN.png  16-bit raw counts (scale in meta.json); absent, with meta.json's
//                       cameras.thermal, for a rig with no thermal camera (a colour-only pour)
//   truth/NNNNNN.png    liquid mask in RGB pixels, 255 = liquid (simulated only); read as 8 bits
//                       (a mask of 0 and 255 alone is stored as a 1-bit PNG, which reads the same)
//   calibration.yaml    the thermal-to-RGB calibration the rig used, when it had one (meta.json's
//                       "calibration" names it); target_mesh.<ext>, a mesh target's own mesh
//                       (truth.target_mesh names it).
// A simulated sequence may store its rgb, depth and thermal images noise-free and name their
// noise in meta.json's "sensor_noise" (format 2); SequenceReader::ReadFrame then returns the
// frame with the noise added, the same bytes as if the noisy images had been stored. Frame i
// has the noise's frame i (`sim record`), or, with "sensor_noise_runs" (format 3: a pour's
// recording of the simulator, whose first frame is not the world's), the runs say: [[first,
// noise], ...], each run from recorded frame `first` to the next run, stored noise-free with the
// noise's frames noise, noise + 1, ..., or stored as seen (noisy) where `noise` is null.
//
// What later stages add beside these, never over them (derived_files.h reads and writes each,
// the CSVs by their header's column names; a pour writes its own through pour_recorder.h):
//   control.csv          the engine, one row per control tick: frame (-1 before the first),
//                        time_s, has_frame, phase, target_ml, estimate_ml, spread_ml, valid,
//                        skipped, tilt_rad, command_rad_s, error_ml, estimate_rate_ml_s,
//                        predicted_ml, stop_reason, filter_ml
//   estimates/<name>.csv one row per frame: index, time_s, estimate_ml (the posterior's median),
//                        spread_ml, skipped; "<estimator>-live" from a pour, "<estimator>" (and
//                        its options) from `decant-cli estimate`
//   groundtruth.csv      one row per frame: index, time_s, viterbi_ml, volume_ml (`groundtruth`);
//                        groundtruth.json beside it: its provenance and the scale correction
//   labels/NNNNNN.png    thermal liquid labels in RGB pixels, 0 / 255 at one bit a pixel
//                        (WriteLabel; `label`, or a pour's live thermal detector);
//                        labels/labels.json how they were made
//   labels_edited/       a person's corrections (label_layer.h): NNNNNN.png, edits.jsonl (one line
//                        a save), scale_anchors.csv (index, scale_ml), autosave/
//   detections/<model>/  a colour detector's P(liquid) × 255 per frame, NNNNNN.png, and
//                        detections.json (model, model_info, roi, frames, encoding,
//                        ms_per_frame), written last (`detect`): without it, a run that did not
//                        finish, which no reader takes
//   cache/               crops made once for training (detector-<size>px.bin,
//                        volume-<detector>-<inputs>-<size>px.bin, versioned, each with a signature
//                        of the files it was made from) and the located container (located.json,
//                        eval::LocatedCachePath); delete freely
//
// The format version (kFormatVersion) is meta.json's: a reader takes every version from
// kOldestFormatVersion up, and refuses a newer one naming it. The derived files have no version
// of their own: their readers take columns by name, so a file with more columns reads, and one
// lacking a column a reader needs is refused naming the column.
//
// The writer puts each frame's images in place (temporary name, then rename) before appending
// its CSV row, and flushes the row, so a writer killed at any moment leaves a sequence that
// reads up to the last complete frame.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "decant/sensors/camera.h"
#include "decant/sensors/frame.h"
#include "decant/sensors/frame_source.h"
#include "decant/sensors/noise.h"

namespace decant::dataset {

// 3: meta.json may hold "sensor_noise_runs" (which noise each frame has; a writer writes 3 only
// for a sequence that has them). 2: meta.json may hold "sensor_noise" (the images are stored
// noise-free; the reader adds the noise). 1: no sensor_noise; still read.
inline constexpr int kFormatVersion = 3;
inline constexpr int kOldestFormatVersion = 1;
inline constexpr int kNoiseRunsFormatVersion = 3;

// A run of a sequence's frames that are stored alike (SequenceMeta::sensor_noise_runs): from
// recorded frame `first_frame` up to the next run's first, noise-free with the noise's frames
// noise_frame, noise_frame + 1, ..., or, with no noise_frame, as the camera delivered them.
struct NoiseRun {
  int first_frame = 0;
  std::optional<int> noise_frame;
  bool operator==(const NoiseRun& o) const {
    return first_frame == o.first_frame && noise_frame == o.noise_frame;
  }
};

// Every number has a plausible range, checked on read and on write (Validate):
//   frame_rate_hz (0, 1000]; initial_volume_ml and target_ml [0, 10000]; depth_unit_m
//   (0, 0.1]; thermal kelvin_per_count (0, 10], offset_kelvin [-1000, 1000]; each camera's
//   intrinsics as sensors::CameraIntrinsics::Validate says and its pose X_WC a rigid transform
//   (orthonormal rotation, det +1, last row 0 0 0 1) within 100 m of the world origin.
// `calibration` names a file inside the sequence's folder (no absolute path, no ".."), as does
// truth.target_mesh: a sequence never points a reader at a file outside itself.
// The rig's cameras (rgb, depth, has_thermal, thermal, thermal_scale, frame_rate_hz,
// depth_unit_m) are sensors::RigCameras' fields: without a thermal camera (`--no-thermal`)
// meta.json has no cameras.thermal and the sequence no thermal/ folder.
struct SequenceMeta : sensors::RigCameras {
  int format_version = 2;  // written as 3 (kNoiseRunsFormatVersion) when sensor_noise_runs is set
  std::string source = "sim";  // "sim" or "robot"
  std::string software_version;
  std::string container_id;  // the target container
  std::string container_name;
  std::string container_mesh_hash;  // of its solid mesh, see MeshHash
  std::string source_container_id;
  double initial_volume_ml = 0.0;
  double target_ml = 0.0;
  std::string calibration;  // what thermal-to-RGB calibration applies; empty if unknown
  std::optional<std::uint64_t> seed;
  // Simulated only: the rgb, depth and thermal PNGs are stored without their sensor noise, and
  // the reader adds this noise (sensors/noise.h) to every frame it reads, bit-exactly.
  std::optional<sensors::SensorNoise> sensor_noise;
  // With sensor_noise: which of the noise's frames each recorded frame has, run by run (NoiseRun;
  // the first run starts at frame 0, each later one after the last); unset, frame i has frame
  // i's. A writer given this set (even empty) decides the runs itself, frame by frame, from each
  // frame's sensors::Frame::noise_free.
  std::optional<std::vector<NoiseRun>> sensor_noise_runs;
  // The noise's frame that recorded frame `index` has, or none when it is stored with its noise.
  std::optional<int> NoiseFrameOf(int index) const;
  nlohmann::json truth = nlohmann::json::object();     // simulation only; evaluation only
  nlohmann::json producer = nlohmann::json::object();  // free-form: what made the sequence

  // Throws InputError naming the field and the problem.
  void Validate() const;
  nlohmann::json ToJson() const;
  // `where` names the file in errors.
  static SequenceMeta FromJson(const nlohmann::json& j, const std::string& where);
};

// A stable hash of a mesh's vertices and triangles ("fnv1a64:<16 hex digits>").
std::string MeshHash(const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<Eigen::Vector3i>& triangles);

// One row of frames.csv.
struct FrameRecord {
  int index = 0;
  double time_s = 0.0;
  double wrist_angle_rad = 0.0;
  double wrist_velocity_rad_s = 0.0;
  std::optional<double> scale_ml;
  std::optional<sensors::FrameTruth> truth;
};

struct WriterOptions {
  // zlib level for PNGs, 0..9, or -1 (the default): rows filtered by their left neighbour and
  // deflated with run-length matches by Decant's own coder (sensors::EncodeFramePng), what zlib
  // level 1 finds with Z_RLE, the fastest measured (see the README's levers table). Lossless at
  // every level.
  int png_compression = -1;
  // Replace an existing sequence directory. Default false: refuse.
  bool overwrite = false;
};

class SequenceWriter {
 public:
  // Creates `dir` (and its parents), writes meta.json and the CSV header. Throws InputError if
  // the directory holds a sequence and overwrite is off, or cannot be written.
  SequenceWriter(std::filesystem::path dir, const SequenceMeta& meta, WriterOptions options = {});
  ~SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;

  // Writes the frame's images, then its row. frame.index must be the next index (0, 1, ...);
  // image sizes must match the cameras in meta; a frame carries a thermal image exactly when
  // the sequence has a thermal camera.
  void Append(const sensors::Frame& frame) { Commit(Encode(frame)); }

  // Append in two steps, for writers that encode several frames at once: Encode checks a frame
  // and encodes its images (it changes nothing, and may run on several threads at once and in
  // any order, though not beside UpdateMeta, whose meta it reads); Commit
  // puts them in place with the frame's row, in index order, one call at a time.
  //
  // With meta's sensor_noise_runs set, a frame whose noise_free images carry meta's
  // sensor_noise, and with that noise added are the frame's own images bit for bit, is stored
  // noise-free, any other as it is; Commit starts a new run (and rewrites meta.json, before the
  // frame's files) whenever a frame is not stored as its run's are.
  struct EncodedFrame {
    int index = 0;
    std::vector<std::pair<std::string, std::vector<unsigned char>>> pngs;  // by channel folder
    std::string row;                                                       // of frames.csv
    std::optional<int> noise_frame;  // stored noise-free, with this frame of the noise
  };
  EncodedFrame Encode(const sensors::Frame& frame) const;
  void Commit(const EncodedFrame& frame);
  // Rewrites meta.json atomically (e.g. to record the outcome at the end). The runs of a writer
  // that decides them, and the noise they name, stay its own, whatever `meta` says.
  void UpdateMeta(const SequenceMeta& meta);
  int frames_written() const { return frames_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  bool StoresNoiseFree(const sensors::Frame& frame) const;
  void WriteMeta(const SequenceMeta& meta) const;

  std::filesystem::path dir_;
  SequenceMeta meta_;
  WriterOptions options_;
  std::FILE* csv_ = nullptr;
  int frames_ = 0;
};

enum Channel : unsigned { kRgb = 1, kDepth = 2, kThermal = 4, kTruthMask = 8, kAllChannels = 15 };

class SequenceReader {
 public:
  // Reads meta.json and frames.csv. A trailing incomplete row (a writer killed mid-line) is
  // ignored; anything else malformed throws InputError with the path and the reason.
  explicit SequenceReader(std::filesystem::path dir);

  const SequenceMeta& meta() const { return meta_; }
  const std::filesystem::path& dir() const { return dir_; }
  int frame_count() const { return static_cast<int>(records_.size()); }
  const FrameRecord& record(int index) const;
  const std::vector<FrameRecord>& records() const { return records_; }
  bool has_truth() const;
  double duration_s() const;
  // The first frame at or after time_s (the last frame past the end); 0 when there are none.
  int FrameAtTime(double time_s) const;
  // Loads frame `index`'s images (the channels asked for); throws InputError for a missing or
  // corrupt PNG or one of the wrong size or type.
  sensors::Frame ReadFrame(int index, unsigned channels = kAllChannels) const;
  // Throws what ReadFrame(index) would throw, without its pixels: every image of the frame checked
  // (sensors::CheckImage), none un-filtered or given its noise. About a third of the work.
  void CheckFrame(int index) const;
  std::filesystem::path ImagePath(const std::string& channel, int index) const;

 private:
  std::filesystem::path dir_;
  SequenceMeta meta_;
  std::vector<FrameRecord> records_;
};

struct CheckReport {
  int frames = 0;
  std::vector<std::string> problems;
  bool ok() const { return problems.empty(); }
};

// Checks every frame of the sequence in `dir` as reading it would (SequenceReader::CheckFrame)
// and reports every problem found (never throws for bad content).
CheckReport CheckSequence(const std::filesystem::path& dir);

// "000123.png"
std::string FrameFileName(int index);

// Whether `name` stays inside the folder it is resolved against: relative, with no ".." part.
bool IsInsideName(const std::string& name);
// `sequence / name` for a file a sequence names in `field`; throws InputError naming the field
// when `name` would leave the sequence's folder.
std::filesystem::path FileInSequence(const std::filesystem::path& sequence, const std::string& name,
                                     const std::string& field);
// Copies `file` into `sequence` as `name` (atomically) and returns `name`: for the files a
// recording refers to (its calibration, a mesh target), so it stays whole when moved.
std::string CopyIntoSequence(const std::filesystem::path& sequence,
                             const std::filesystem::path& file, const std::string& name);
// For a recorder whose truth.target_mesh is the mesh file it was given (a path of the caller's):
// renames it in `meta` to the copy's name inside the sequence ("target_mesh.<ext>") and returns
// the file to copy there (CopyIntoSequence, once the writer exists); empty when there is none.
std::filesystem::path TakeTargetMesh(SequenceMeta& meta);

// The sizes of the regular files under `dir`, added up.
std::uintmax_t DirectoryBytes(const std::filesystem::path& dir);

// Writes `bytes` to `path` through a temporary name and a rename.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace decant::dataset
