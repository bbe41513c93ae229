#include "decant/dataset/sequence.h"

#include <algorithm>

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <system_error>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/csv.h"
#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/base/number_format.h"
#include "decant/sensors/image_file.h"

namespace decant::dataset {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kCsvHeader =
    "index,time_s,wrist_angle_rad,wrist_velocity_rad_s,scale_ml,true_source_ml,true_in_flight_ml,"
    "true_target_ml,true_spilled_ml";
constexpr int kCsvColumns = 9;

json CameraToJson(const sensors::Camera& c) {
  const auto& k = c.intrinsics;
  return {{"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"X_WC", sensors::ToRowMajor(c.X_WC)}};
}

sensors::Camera CameraFromJson(const JsonFields& f, const std::string& name) {
  sensors::Camera c;
  c.name = name;
  c.intrinsics.width = f.Integer("width");
  c.intrinsics.height = f.Integer("height");
  c.intrinsics.fx = f.Number("fx");
  c.intrinsics.fy = f.Number("fy");
  c.intrinsics.cx = f.Number("cx");
  c.intrinsics.cy = f.Number("cy");
  c.X_WC = sensors::FromRowMajor(f.Numbers<16>("X_WC"));
  c.intrinsics.Validate(f.what() + ": cameras." + name);
  return c;
}

std::string Optional(const std::optional<double>& v) {
  return v ? Shortest(*v) : std::string();
}

std::optional<double> ParseCell(const std::string& cell, const std::string& where,
                                const char* column) {
  if (cell.empty()) return std::nullopt;
  double v = 0.0;
  const auto res = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (res.ec != std::errc() || res.ptr != cell.data() + cell.size() || !std::isfinite(v)) {
    throw InputError(where + ": column '" + column + "': '" + cell + "' is not a number");
  }
  return v;
}

const sensors::Camera& CameraFor(const SequenceMeta& meta, const std::string& channel) {
  if (channel == "depth") return meta.depth;
  if (channel == "thermal") return meta.thermal;
  return meta.rgb;  // rgb and truth masks are in RGB pixels
}

int ExpectedType(const std::string& channel) {
  if (channel == "rgb") return CV_8UC3;
  if (channel == "truth") return CV_8UC1;
  return CV_16UC1;
}

}  // namespace

std::string FrameFileName(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.png", index);
  return buf;
}

std::uintmax_t DirectoryBytes(const fs::path& dir) {
  std::uintmax_t total = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec)) total += it->file_size(ec);
  }
  return total;
}

void WriteFileAtomically(const fs::path& path, const std::string& bytes) {
  decant::WriteFileAtomically(path, bytes);
}

fs::path TakeTargetMesh(SequenceMeta& meta) {
  if (!meta.truth.is_object() || !meta.truth.contains("target_mesh") ||
      !meta.truth["target_mesh"].is_string())
    return {};
  const fs::path file = meta.truth["target_mesh"].get<std::string>();
  meta.truth["target_mesh"] = "target_mesh" + file.extension().string();
  return file;
}

bool IsInsideName(const std::string& name) {
  const fs::path p(name);
  if (name.empty() || p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  for (const auto& part : p)
    if (part == "..") return false;
  return true;
}

fs::path FileInSequence(const fs::path& sequence, const std::string& name,
                        const std::string& field) {
  if (!IsInsideName(name)) {
    throw InputError("sequence '" + sequence.string() + "': field '" + field + "': '" + name +
                     "' is outside the sequence; expected a file inside its folder");
  }
  return sequence / name;
}

std::string CopyIntoSequence(const fs::path& sequence, const fs::path& file,
                             const std::string& name) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("cannot read '" + file.string() + "' to copy into the sequence");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WriteFileAtomically(sequence / name, bytes);
  return name;
}

std::string MeshHash(const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<Eigen::Vector3i>& triangles) {
  Fnv1a h;
  for (const auto& v : vertices) {
    // Round to 0.1 micrometre so the hash survives float round trips through mesh files.
    for (int k = 0; k < 3; ++k) {
      const long long q = std::llround(v[k] * 1e7);
      h.Mix(&q, sizeof q);
    }
  }
  for (const auto& t : triangles)
    h.Mix(t.data(), 3 * sizeof(int));
  return h.Hex();
}

void SequenceMeta::Validate() const {
  auto fail = [](const std::string& field, const std::string& why) {
    throw InputError("sequence meta: field '" + field + "': " + why);
  };
  if (format_version < kOldestFormatVersion || format_version > kFormatVersion) {
    fail("format_version", std::to_string(format_version) + "; expected " +
                               std::to_string(kOldestFormatVersion) + ".." +
                               std::to_string(kFormatVersion));
  }
  if (sensor_noise) {
    if (format_version < 2) fail("sensor_noise", "needs format_version 2");
    if (source != "sim") fail("sensor_noise", "only a simulated sequence may regenerate noise");
    sensor_noise->Validate("sequence meta");
  }
  if (sensor_noise_runs) {
    if (!sensor_noise) fail("sensor_noise_runs", "needs sensor_noise");
    for (std::size_t k = 0; k < sensor_noise_runs->size(); ++k) {
      const NoiseRun& r = (*sensor_noise_runs)[k];
      const std::string at = "sensor_noise_runs[" + std::to_string(k) + "]";
      if (k == 0 && r.first_frame != 0) fail(at, "the first run starts at frame 0");
      if (k > 0 && r.first_frame <= (*sensor_noise_runs)[k - 1].first_frame)
        fail(at, "starts at frame " + std::to_string(r.first_frame) + ", not after the run before");
      if (r.noise_frame && *r.noise_frame < 0) fail(at, "a noise frame below 0");
    }
  }
  if (source != "sim" && source != "robot")
    fail("source", "expected \"sim\" or \"robot\", got \"" + source + "\"");
  auto within = [&](const char* field, double v, double lo, double hi, bool open_below) {
    const bool ok = std::isfinite(v) && (open_below ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
      std::ostringstream why;
      why << Shortest(v) << "; expected " << (open_below ? "(" : "[") << lo << ", " << hi << "]";
      fail(field, why.str());
    }
  };
  within("frame_rate_hz", frame_rate_hz, 0.0, 1000.0, true);
  within("initial_volume_ml", initial_volume_ml, 0.0, 10000.0, false);
  within("target_ml", target_ml, 0.0, 10000.0, false);
  within("cameras.depth.depth_unit_m", depth_unit_m, 0.0, 0.1, true);
  std::vector<const sensors::Camera*> cameras{&rgb, &depth};
  if (has_thermal) {
    within("cameras.thermal.kelvin_per_count", thermal_scale.kelvin_per_count, 0.0, 10.0, true);
    within("cameras.thermal.offset_kelvin", thermal_scale.offset_kelvin, -1000.0, 1000.0, false);
    cameras.push_back(&thermal);
  }
  for (const sensors::Camera* c : cameras) {
    c->intrinsics.Validate("sequence meta: cameras." + c->name);
    const std::string why = sensors::RigidTransformProblem(c->X_WC, 100.0);
    if (!why.empty()) fail("cameras." + c->name + ".X_WC", why);
  }
  if (!calibration.empty() && !IsInsideName(calibration)) {
    fail("calibration",
         "'" + calibration + "' is outside the sequence; expected a file inside its folder");
  }
  if (truth.is_object() && truth.contains("target_mesh") && truth["target_mesh"].is_string() &&
      !IsInsideName(truth["target_mesh"].get<std::string>())) {
    fail("truth.target_mesh", "'" + truth["target_mesh"].get<std::string>() +
                                  "' is outside the sequence; expected a file inside its folder");
  }
}

std::optional<int> SequenceMeta::NoiseFrameOf(int index) const {
  if (!sensor_noise) return std::nullopt;
  if (!sensor_noise_runs) return index;
  const std::vector<NoiseRun>& runs = *sensor_noise_runs;
  auto after = std::upper_bound(runs.begin(), runs.end(), index,
                                [](int i, const NoiseRun& r) { return i < r.first_frame; });
  if (after == runs.begin()) return std::nullopt;
  const NoiseRun& run = *std::prev(after);
  if (!run.noise_frame) return std::nullopt;
  const std::int64_t frame = std::int64_t{*run.noise_frame} + index - run.first_frame;
  if (frame > std::numeric_limits<int>::max()) {
    throw InputError("sequence meta: field 'sensor_noise_runs': frame " + std::to_string(index) +
                     " would have noise frame " + std::to_string(frame) + ", past the last");
  }
  return static_cast<int>(frame);
}

json SequenceMeta::ToJson() const {
  json j;
  // The lowest version that holds what is written: 3 only with the runs (a meta read as 3 and
  // written without them, as a bag's import does, is 2 again).
  j["format_version"] = sensor_noise_runs ? std::max(format_version, kNoiseRunsFormatVersion)
                                          : std::min(format_version, kNoiseRunsFormatVersion - 1);
  j["source"] = source;
  j["software_version"] = software_version;
  j["container"] = {
      {"id", container_id}, {"name", container_name}, {"mesh_hash", container_mesh_hash}};
  j["source_container"] = {{"id", source_container_id}};
  j["frame_rate_hz"] = frame_rate_hz;
  j["cameras"] = {{"rgb", CameraToJson(rgb)}, {"depth", CameraToJson(depth)}};
  j["cameras"]["depth"]["depth_unit_m"] = depth_unit_m;
  if (has_thermal) {
    j["cameras"]["thermal"] = CameraToJson(thermal);
    j["cameras"]["thermal"]["kelvin_per_count"] = thermal_scale.kelvin_per_count;
    j["cameras"]["thermal"]["offset_kelvin"] = thermal_scale.offset_kelvin;
    j["cameras"]["thermal"]["celsius"] = "raw * kelvin_per_count + offset_kelvin - 273.15";
  }
  j["initial_volume_ml"] = initial_volume_ml;
  j["target_ml"] = target_ml;
  j["calibration"] = calibration;
  j["seed"] = seed ? json(*seed) : json(nullptr);
  if (sensor_noise) j["sensor_noise"] = sensor_noise->ToJson();
  if (sensor_noise_runs) {
    json runs = json::array();
    for (const NoiseRun& r : *sensor_noise_runs)
      runs.push_back({r.first_frame, r.noise_frame ? json(*r.noise_frame) : json(nullptr)});
    j["sensor_noise_runs"] = std::move(runs);
  }
  j["truth"] = truth;
  j["producer"] = producer;
  return j;
}

SequenceMeta SequenceMeta::FromJson(const json& j, const std::string& where) {
  const JsonFields f(j, where);
  SequenceMeta m;
  m.format_version = f.Integer("format_version");
  if (m.format_version < kOldestFormatVersion || m.format_version > kFormatVersion) {
    f.Fail("format_version", std::to_string(kOldestFormatVersion) + ".." +
                                 std::to_string(kFormatVersion) + " (the sequence has " +
                                 std::to_string(m.format_version) +
                                 "; this Decant reads no other)");
  }
  m.source = f.String("source");
  if (m.source != "sim" && m.source != "robot") f.Fail("source", "\"sim\" or \"robot\"");
  m.software_version = f.String("software_version", "");
  const JsonFields container = f.Object("container");
  m.container_id = container.String("id");
  m.container_name = container.String("name", m.container_id);
  m.container_mesh_hash = container.String("mesh_hash", "");
  if (f.Has("source_container"))
    m.source_container_id = f.Object("source_container").String("id", "");
  m.frame_rate_hz = f.Number("frame_rate_hz");
  const JsonFields cameras = f.Object("cameras");
  m.rgb = CameraFromJson(cameras.Object("rgb"), "rgb");
  const JsonFields depth = cameras.Object("depth");
  m.depth = CameraFromJson(depth, "depth");
  m.depth_unit_m = depth.Number("depth_unit_m", 0.001);
  m.has_thermal = cameras.Has("thermal");  // absent: a rig with no thermal camera
  if (m.has_thermal) {
    const JsonFields thermal = cameras.Object("thermal");
    m.thermal = CameraFromJson(thermal, "thermal");
    m.thermal_scale.kelvin_per_count = thermal.Number("kelvin_per_count");
    m.thermal_scale.offset_kelvin = thermal.Number("offset_kelvin", 0.0);
  }
  m.initial_volume_ml = f.Number("initial_volume_ml");
  m.target_ml = f.Number("target_ml");
  m.calibration = f.String("calibration", "");
  if (f.Has("seed")) {
    if (!f.Raw("seed").is_number_unsigned()) f.Fail("seed", "a non-negative integer or null");
    m.seed = f.Raw("seed").get<std::uint64_t>();
  }
  if (f.Has("sensor_noise")) {
    if (m.format_version < 2) f.Fail("sensor_noise", "absent in format_version 1");
    m.sensor_noise = sensors::SensorNoise::FromJson(f.Raw("sensor_noise"), where);
  }
  if (f.Has("sensor_noise_runs")) {
    if (m.format_version < kNoiseRunsFormatVersion)
      f.Fail("sensor_noise_runs", "absent before format_version 3");
    const json& runs = f.Raw("sensor_noise_runs");
    if (!runs.is_array()) f.Fail("sensor_noise_runs", "an array of [first_frame, noise_frame]");
    // A frame number is a non-negative int; a run's noise frame may also be null.
    auto frame_number = [](const json& v) {
      return v.is_number_unsigned() && v.get<std::uint64_t>() <= std::numeric_limits<int>::max();
    };
    std::vector<NoiseRun>& out = m.sensor_noise_runs.emplace();
    for (const json& r : runs) {
      if (!r.is_array() || r.size() != 2 || !frame_number(r[0]) ||
          !(r[1].is_null() || frame_number(r[1]))) {
        f.Fail("sensor_noise_runs",
               "runs of [first_frame, noise_frame or null], each a non-negative integer");
      }
      out.push_back(
          {r[0].get<int>(), r[1].is_null() ? std::nullopt : std::optional<int>(r[1].get<int>())});
    }
  }
  if (f.Has("truth")) m.truth = f.Raw("truth");
  if (f.Has("producer")) m.producer = f.Raw("producer");
  try {
    m.Validate();
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  return m;
}

SequenceWriter::SequenceWriter(fs::path dir, const SequenceMeta& meta, WriterOptions options)
    : dir_(std::move(dir)), meta_(meta), options_(options) {
  // A writer that decides the runs starts them at its first frame.
  if (meta_.sensor_noise_runs) meta_.sensor_noise_runs->clear();
  meta_.Validate();
  if (options_.png_compression < -1 || options_.png_compression > 9) {
    throw InputError("png_compression = " + std::to_string(options_.png_compression) +
                     ": expected 0..9, or -1 for the fast default");
  }
  if (fs::exists(dir_ / "meta.json") || fs::exists(dir_ / "frames.csv")) {
    if (!options_.overwrite) {
      throw InputError("sequence '" + dir_.string() +
                       "' already exists (use an empty directory, or overwrite)");
    }
    for (const char* sub : {"rgb", "depth", "thermal", "truth", "labels"})
      fs::remove_all(dir_ / sub);
    fs::remove(dir_ / "frames.csv");
    fs::remove(dir_ / "meta.json");
  }
  std::error_code ec;
  fs::create_directories(dir_ / "rgb", ec);
  if (!ec) fs::create_directories(dir_ / "depth", ec);
  if (!ec && meta_.has_thermal) fs::create_directories(dir_ / "thermal", ec);
  if (ec) throw InputError("cannot create sequence '" + dir_.string() + "': " + ec.message());
  UpdateMeta(meta_);
  csv_ = std::fopen((dir_ / "frames.csv").c_str(), "wb");
  if (csv_ == nullptr) throw InputError("cannot write '" + (dir_ / "frames.csv").string() + "'");
  std::fprintf(csv_, "%s\n", kCsvHeader);
  std::fflush(csv_);
}

SequenceWriter::~SequenceWriter() {
  if (csv_ != nullptr) std::fclose(csv_);
}

void SequenceWriter::UpdateMeta(const SequenceMeta& meta) {
  SequenceMeta next = meta;
  // The writer's own: the runs it decided, and the noise they name (another noise would change
  // how every frame already written reads).
  if (meta_.sensor_noise_runs) next.sensor_noise = meta_.sensor_noise;
  next.sensor_noise_runs = meta_.sensor_noise_runs;
  next.Validate();
  meta_ = std::move(next);
  WriteMeta(meta_);
}

void SequenceWriter::WriteMeta(const SequenceMeta& meta) const {
  WriteFileAtomically(dir_ / "meta.json", meta.ToJson().dump(2) + "\n");
}

bool SequenceWriter::StoresNoiseFree(const sensors::Frame& frame) const {
  const sensors::NoiseFreeImages* clean = frame.noise_free.get();
  if (!meta_.sensor_noise_runs || !meta_.sensor_noise || clean == nullptr ||
      !(clean->noise == *meta_.sensor_noise) || clean->noise_frame < 0)
    return false;
  // Checked, not trusted: the noise-free images with their noise added are the frame's own, bit
  // for bit (an image drawn on after capture, or swapped, is stored as it is). About 0.8 ms a
  // frame, against the noisy PNGs' 20 ms; compared row by row as bytes (cv::norm's largest
  // difference took 0.6 ms more).
  cv::Mat rgb = clean->rgb.clone(), depth = clean->depth_mm.clone(),
          thermal = clean->thermal.clone();
  sensors::SensorNoiseModel::Shared(clean->noise)
      ->Apply(clean->noise_frame, &rgb, &depth, &thermal);
  auto same = [](const cv::Mat& a, const cv::Mat& b) {
    if (a.empty() || b.empty()) return a.empty() && b.empty();
    if (a.size() != b.size() || a.type() != b.type()) return false;
    const std::size_t row_bytes = a.cols * a.elemSize();
    for (int r = 0; r < a.rows; ++r) {
      if (std::memcmp(a.ptr(r), b.ptr(r), row_bytes) != 0) return false;
    }
    return true;
  };
  return same(rgb, frame.rgb) && same(depth, frame.depth_mm) && same(thermal, frame.thermal);
}

namespace {
bool IsZeroOr255(const cv::Mat& mask) {
  for (int r = 0; r < mask.rows; ++r) {
    const uchar* row = mask.ptr<uchar>(r);
    for (int c = 0; c < mask.cols; ++c)
      if (row[c] != 0 && row[c] != 255) return false;
  }
  return true;
}
}  // namespace

SequenceWriter::EncodedFrame SequenceWriter::Encode(const sensors::Frame& frame) const {
  // Check everything first, then encode the images in parallel (most of a frame's cost).
  struct Job {
    std::string channel;
    const cv::Mat* image;
    std::vector<uchar> png;
  };
  // A simulated camera's images go to disk noise-free where the meta names their noise.
  const sensors::NoiseFreeImages* clean = StoresNoiseFree(frame) ? frame.noise_free.get() : nullptr;
  std::vector<Job> jobs{{"rgb", clean ? &clean->rgb : &frame.rgb, {}},
                        {"depth", clean ? &clean->depth_mm : &frame.depth_mm, {}}};
  if (meta_.has_thermal) {
    jobs.push_back({"thermal", clean ? &clean->thermal : &frame.thermal, {}});
  } else if (!frame.thermal.empty()) {
    throw InputError("frame " + std::to_string(frame.index) + ": a thermal image, but sequence '" +
                     dir_.string() + "' has no thermal camera");
  }
  if (!frame.truth_mask.empty()) jobs.push_back({"truth", &frame.truth_mask, {}});
  for (const Job& job : jobs) {
    const cv::Mat& image = *job.image;
    const auto& k = CameraFor(meta_, job.channel).intrinsics;
    if (image.empty())
      throw InputError("frame " + std::to_string(frame.index) + ": no " + job.channel + " image");
    if (image.cols != k.width || image.rows != k.height ||
        image.type() != ExpectedType(job.channel)) {
      throw InputError("frame " + std::to_string(frame.index) + ": " + job.channel + " image is " +
                       std::to_string(image.cols) + "x" + std::to_string(image.rows) + " type " +
                       std::to_string(image.type()) + "; expected " + std::to_string(k.width) +
                       "x" + std::to_string(k.height) + " type " +
                       std::to_string(ExpectedType(job.channel)));
    }
  }
  std::vector<char> encoded(jobs.size(), 0);
  cv::parallel_for_(cv::Range(0, static_cast<int>(jobs.size())), [&](const cv::Range& range) {
    for (int j = range.start; j < range.end; ++j) {
      // A truth mask of 0 and 255 alone (every simulated one) is stored at one bit a pixel: it
      // reads back as the same 8-bit mask, and encodes in half the time.
      const bool bilevel = jobs[j].channel == "truth" && IsZeroOr255(*jobs[j].image);
      if (options_.png_compression < 0 && !bilevel) {
        // With no level given, each row is filtered by its left neighbour (SUB) and deflated with
        // run-length matches, by Decant's own coder (sensors::EncodeFramePng: OpenCV's fast
        // settings, coded faster); a level given makes libpng try all five filters per row,
        // twice as slow for images no smaller (measured: README, levers table).
        encoded[j] = sensors::EncodeFramePng(*jobs[j].image, jobs[j].png) ? 1 : 0;
        continue;
      }
      std::vector<int> params;
      if (options_.png_compression >= 0) {
        params = {cv::IMWRITE_PNG_COMPRESSION, options_.png_compression, cv::IMWRITE_PNG_STRATEGY,
                  cv::IMWRITE_PNG_STRATEGY_RLE};
      }
      if (bilevel) {
        params.push_back(cv::IMWRITE_PNG_BILEVEL);
        params.push_back(1);
      }
      encoded[j] = sensors::EncodeImage(".png", *jobs[j].image, jobs[j].png, params) ? 1 : 0;
    }
  });
  EncodedFrame out;
  out.index = frame.index;
  if (clean) out.noise_frame = clean->noise_frame;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (!encoded[j]) throw InputError("cannot encode " + jobs[j].channel + " PNG");
    out.pngs.emplace_back(jobs[j].channel, std::move(jobs[j].png));
  }
  out.row = std::to_string(frame.index) + "," + Shortest(frame.time_s) + "," +
            Shortest(frame.wrist_angle_rad) + "," + Shortest(frame.wrist_velocity_rad_s) + "," +
            Optional(frame.scale_ml);
  if (frame.truth) {
    const auto& t = *frame.truth;
    out.row += "," + Shortest(t.source_ml) + "," + Shortest(t.in_flight_ml) + "," +
               Shortest(t.target_ml) + "," + Shortest(t.spilled_ml);
  } else {
    out.row += ",,,,";
  }
  out.row += "\n";
  return out;
}

void SequenceWriter::Commit(const EncodedFrame& frame) {
  if (frame.index != frames_) {
    throw InputError("sequence '" + dir_.string() + "': frame index " +
                     std::to_string(frame.index) + " appended; expected " +
                     std::to_string(frames_));
  }
  if (meta_.sensor_noise_runs) {
    // Before the frame's files: meta.json always says how every frame on disk is stored.
    // The last run goes on if it says of this frame what the frame is.
    std::vector<NoiseRun>& runs = *meta_.sensor_noise_runs;
    if (runs.empty() || meta_.NoiseFrameOf(frame.index) != frame.noise_frame) {
      // Kept only once on disk: a meta.json that cannot be written leaves the runs as they were.
      SequenceMeta next = meta_;
      next.sensor_noise_runs->push_back({frame.index, frame.noise_frame});
      WriteMeta(next);
      runs.push_back({frame.index, frame.noise_frame});
    }
  }
  for (const auto& [channel, png] : frame.pngs) {
    fs::create_directories(dir_ / channel);
    WriteFileAtomically(dir_ / channel / FrameFileName(frame.index),
                        std::string(png.begin(), png.end()));
  }
  if (std::fwrite(frame.row.data(), 1, frame.row.size(), csv_) != frame.row.size() ||
      std::fflush(csv_) != 0) {
    throw InputError("cannot append to '" + (dir_ / "frames.csv").string() +
                     "': " + WriteErrorText(errno));
  }
  ++frames_;
}

SequenceReader::SequenceReader(fs::path dir) : dir_(std::move(dir)) {
  if (!fs::is_directory(dir_))
    throw InputError("sequence '" + dir_.string() + "': not a directory");
  const fs::path meta_path = dir_ / "meta.json";
  if (!fs::exists(meta_path))
    throw InputError("sequence '" + dir_.string() + "': missing meta.json");
  meta_ = SequenceMeta::FromJson(ReadJsonFile(meta_path, "sequence meta"),
                                 "sequence meta '" + meta_path.string() + "'");

  const fs::path csv_path = dir_ / "frames.csv";
  if (!fs::exists(csv_path))
    throw InputError("sequence '" + dir_.string() + "': missing frames.csv");
  if (!fs::is_regular_file(csv_path))
    throw InputError("sequence '" + dir_.string() + "': frames.csv is not a file");
  const std::optional<std::string> read = ReadWholeFile(csv_path);
  if (!read) throw InputError("sequence '" + dir_.string() + "': cannot open frames.csv");
  const std::string& text = *read;
  std::size_t pos = text.find('\n');
  if (pos == std::string::npos || text.substr(0, pos) != kCsvHeader) {
    throw InputError("'" + csv_path.string() + "': first line is not the frames.csv header '" +
                     std::string(kCsvHeader) + "'");
  }
  int line_no = 1;
  for (std::size_t start = pos + 1; start < text.size();) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) break;  // a row cut short by a killed writer
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    std::string where = "'";
    where.append(csv_path.string()).append("' line ").append(std::to_string(line_no));
    const auto cells = SplitCsvRow(line);
    if (static_cast<int>(cells.size()) != kCsvColumns) {
      throw InputError(where + ": " + std::to_string(cells.size()) + " columns; expected " +
                       std::to_string(kCsvColumns));
    }
    FrameRecord r;
    const auto index = ParseCell(cells[0], where, "index");
    const auto time = ParseCell(cells[1], where, "time_s");
    if (!index || !time) throw InputError(where + ": index and time_s are required");
    // Compared as read, before any narrowing: an index of 4.7e13 is out of order, not undefined.
    if (*index != static_cast<double>(records_.size())) {
      throw InputError(where + ": frame index " + cells[0] + " out of order; expected " +
                       std::to_string(records_.size()));
    }
    r.index = static_cast<int>(records_.size());
    r.time_s = *time;
    r.wrist_angle_rad = ParseCell(cells[2], where, "wrist_angle_rad").value_or(0.0);
    r.wrist_velocity_rad_s = ParseCell(cells[3], where, "wrist_velocity_rad_s").value_or(0.0);
    r.scale_ml = ParseCell(cells[4], where, "scale_ml");
    const auto s = ParseCell(cells[5], where, "true_source_ml");
    if (s) {
      sensors::FrameTruth t;
      t.source_ml = *s;
      t.in_flight_ml = ParseCell(cells[6], where, "true_in_flight_ml").value_or(0.0);
      t.target_ml = ParseCell(cells[7], where, "true_target_ml").value_or(0.0);
      t.spilled_ml = ParseCell(cells[8], where, "true_spilled_ml").value_or(0.0);
      r.truth = t;
    }
    if (!records_.empty() && !(r.time_s > records_.back().time_s)) {
      throw InputError(where + ": time_s " + Shortest(r.time_s) + " does not increase");
    }
    records_.push_back(r);
  }
}

const FrameRecord& SequenceReader::record(int index) const {
  if (index < 0 || index >= frame_count()) {
    throw InputError("sequence '" + dir_.string() + "': no frame " + std::to_string(index) +
                     " (it has " + std::to_string(frame_count()) + ")");
  }
  return records_[index];
}

bool SequenceReader::has_truth() const {
  return !records_.empty() && records_.front().truth.has_value();
}

double SequenceReader::duration_s() const {
  if (records_.size() < 2) return 0.0;
  return records_.back().time_s - records_.front().time_s + 1.0 / meta_.frame_rate_hz;
}

int SequenceReader::FrameAtTime(double time_s) const {
  const auto it = std::lower_bound(records_.begin(), records_.end(), time_s,
                                   [](const FrameRecord& r, double t) { return r.time_s < t; });
  return static_cast<int>(std::min<std::ptrdiff_t>(
      it - records_.begin(), std::max<std::ptrdiff_t>(0, std::ssize(records_) - 1)));
}

fs::path SequenceReader::ImagePath(const std::string& channel, int index) const {
  return dir_ / channel / FrameFileName(index);
}

namespace {
// Frame `index`'s image of `channel` at `path`, as its camera must have made it (its size and
// pixel type), the header's size checked before decoding (a bomb is refused before it is
// allocated). With `pixels` false it is only checked so (sensors::CheckImage: every error the
// same, no pixels) and an empty Mat is returned.
cv::Mat LoadFrameImage(const SequenceMeta& meta, const fs::path& path, const std::string& channel,
                       int index, bool pixels) {
  if (!fs::exists(path)) throw InputError("'" + path.string() + "': missing");
  const int flags = channel == "rgb"
                        ? cv::IMREAD_COLOR
                        : (channel == "truth" ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED);
  const auto& k = CameraFor(meta, channel).intrinsics;
  const std::string what = channel + " frame " + std::to_string(index);
  const int max_side = std::max(k.width, k.height);
  cv::Mat image;
  sensors::ImageShape shape;
  if (pixels) {
    image = sensors::ReadImage(path, flags, what, max_side);
    shape = {image.size(), image.type()};
  } else {
    shape = sensors::CheckImage(path, flags, what, max_side);
  }
  if (shape.size.width != k.width || shape.size.height != k.height) {
    throw InputError("'" + path.string() + "': " + std::to_string(shape.size.width) + "x" +
                     std::to_string(shape.size.height) + "; expected " + std::to_string(k.width) +
                     "x" + std::to_string(k.height));
  }
  if (shape.type != ExpectedType(channel)) {
    throw InputError("'" + path.string() + "': wrong pixel type (" +
                     (CV_MAT_DEPTH(shape.type) == CV_8U ? "8" : "16") + "-bit, " +
                     std::to_string(CV_MAT_CN(shape.type)) + " channels) for " + channel);
  }
  return image;
}
}  // namespace

sensors::Frame SequenceReader::ReadFrame(int index, unsigned channels) const {
  const FrameRecord& r = record(index);
  sensors::Frame frame;
  frame.index = r.index;
  frame.time_s = r.time_s;
  frame.wrist_angle_rad = r.wrist_angle_rad;
  frame.wrist_velocity_rad_s = r.wrist_velocity_rad_s;
  frame.scale_ml = r.scale_ml;
  frame.truth = r.truth;
  auto load = [&](const std::string& channel) {
    return LoadFrameImage(meta_, ImagePath(channel, index), channel, index, /*pixels=*/true);
  };
  if (channels & kRgb) frame.rgb = load("rgb");
  if (channels & kDepth) frame.depth_mm = load("depth");
  if ((channels & kThermal) && meta_.has_thermal) frame.thermal = load("thermal");
  if (channels & (kRgb | kDepth | kThermal)) {
    if (const std::optional<int> noise = meta_.NoiseFrameOf(frame.index)) {
      sensors::SensorNoiseModel::Shared(*meta_.sensor_noise)
          ->Apply(*noise, &frame.rgb, &frame.depth_mm, &frame.thermal);
    }
  }
  if ((channels & kTruthMask) && fs::exists(ImagePath("truth", index)))
    frame.truth_mask = load("truth");
  return frame;
}

void SequenceReader::CheckFrame(int index) const {
  const FrameRecord& r = record(index);
  auto check = [&](const std::string& channel) {
    (void)LoadFrameImage(meta_, ImagePath(channel, index), channel, index, /*pixels=*/false);
  };
  check("rgb");
  check("depth");
  if (meta_.has_thermal) check("thermal");
  (void)meta_.NoiseFrameOf(r.index);  // the noise it would be read with
  if (fs::exists(ImagePath("truth", index))) check("truth");
}

CheckReport CheckSequence(const fs::path& dir) {
  CheckReport report;
  try {
    const SequenceReader reader(dir);
    report.frames = reader.frame_count();
    if (report.frames == 0) report.problems.push_back("'" + dir.string() + "': no frames");
    for (int i = 0; i < reader.frame_count(); ++i) {
      try {
        reader.CheckFrame(i);
      } catch (const InputError& e) {
        report.problems.emplace_back(e.what());
      }
    }
  } catch (const InputError& e) {
    report.problems.emplace_back(e.what());
  }
  return report;
}

}  // namespace decant::dataset
