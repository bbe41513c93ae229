#include "decant/dataset/label_export.h"

#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/number_format.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"

namespace decant::dataset {
namespace fs = std::filesystem;

nlohmann::json EncodeCocoRle(const cv::Mat& mask) {
  if (mask.empty() || mask.type() != CV_8UC1) throw InputError("COCO RLE: expected a CV_8UC1 mask");
  std::vector<int> counts;
  bool current = false;
  int run = 0;
  for (int x = 0; x < mask.cols; ++x) {
    for (int y = 0; y < mask.rows; ++y) {
      const bool set = mask.at<uchar>(y, x) != 0;
      if (set != current) {
        counts.push_back(run);
        run = 0;
        current = set;
      }
      ++run;
    }
  }
  counts.push_back(run);
  return {{"size", {mask.rows, mask.cols}}, {"counts", counts}};
}

cv::Mat DecodeCocoRle(const nlohmann::json& rle) {
  try {
    const int h = rle.at("size").at(0), w = rle.at("size").at(1);
    if (h <= 0 || w <= 0) throw InputError("COCO RLE: size must be positive");
    cv::Mat mask = cv::Mat::zeros(h, w, CV_8UC1);
    long long at = 0;
    bool set = false;
    for (const auto& c : rle.at("counts")) {
      const long long n = c.get<long long>();
      if (n < 0 || at + n > static_cast<long long>(h) * w)
        throw InputError("COCO RLE: counts run past the mask");
      for (long long k = 0; k < n; ++k, ++at) {
        if (set) mask.at<uchar>(static_cast<int>(at % h), static_cast<int>(at / h)) = 255;
      }
      set = !set;
    }
    if (at != static_cast<long long>(h) * w)
      throw InputError("COCO RLE: counts do not cover the mask");
    return mask;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("COCO RLE: ") + e.what());
  }
}

LabelExportResult ExportCoco(const fs::path& sequence, const fs::path& out) {
  const SequenceReader reader(sequence);
  const LabelLayer layer(sequence);
  nlohmann::json images = nlohmann::json::array(), annotations = nlohmann::json::array();
  LabelExportResult r;
  for (int i = 0; i < reader.frame_count(); ++i) {
    const cv::Mat label = layer.Effective(i);
    if (label.empty()) continue;
    images.push_back({{"id", i},
                      {"file_name", "rgb/" + FrameFileName(i)},
                      {"width", label.cols},
                      {"height", label.rows},
                      {"time_s", reader.record(i).time_s}});
    const cv::Rect box = cv::boundingRect(label);
    annotations.push_back({{"id", i + 1},
                           {"image_id", i},
                           {"category_id", 1},
                           {"iscrowd", 1},
                           {"area", cv::countNonZero(label)},
                           {"bbox", {box.x, box.y, box.width, box.height}},
                           {"segmentation", EncodeCocoRle(label)},
                           {"corrected", layer.IsEdited(i)}});
    ++r.frames;
    r.corrected_frames += layer.IsEdited(i) ? 1 : 0;
  }
  if (r.frames == 0)
    throw InputError("sequence '" + sequence.string() + "': no labels to export (run `label`)");
  const nlohmann::json coco = {
      {"info",
       {{"description", "Decant liquid labels"}, {"sequence", fs::absolute(sequence).string()}}},
      {"images", images},
      {"annotations", annotations},
      {"categories", {{{"id", 1}, {"name", "liquid"}, {"supercategory", "liquid"}}}}};
  WriteFileAtomically(out, coco.dump() + "\n");
  return r;
}

LabelExportResult ExportIndexMasks(const fs::path& sequence, const fs::path& dir) {
  const SequenceReader reader(sequence);
  const LabelLayer layer(sequence);
  fs::create_directories(dir);
  LabelExportResult r;
  for (int i = 0; i < reader.frame_count(); ++i) {
    const cv::Mat label = layer.Effective(i);
    if (label.empty()) continue;
    cv::Mat index;
    cv::Mat(label != 0).convertTo(index, CV_8UC1, 1.0 / 255.0);
    sensors::WriteImage(dir / FrameFileName(i), index);
    ++r.frames;
    r.corrected_frames += layer.IsEdited(i) ? 1 : 0;
  }
  if (r.frames == 0)
    throw InputError("sequence '" + sequence.string() + "': no labels to export (run `label`)");
  return r;
}

std::vector<std::string> ExportVolumesCsv(const fs::path& sequence, const fs::path& out) {
  const SequenceReader reader(sequence);
  std::vector<std::string> names{"index", "time_s", "scale_ml"};
  std::vector<std::vector<std::string>> columns(reader.frame_count());
  for (int i = 0; i < reader.frame_count(); ++i) {
    const auto& rec = reader.record(i);
    std::ostringstream t;
    t.precision(10);
    t << rec.time_s;
    columns[i] = {std::to_string(i), t.str(), rec.scale_ml ? std::to_string(*rec.scale_ml) : ""};
  }
  // A person's scale anchors, beside (not over) the recorded readings.
  const auto anchors = LabelLayer(sequence).ScaleAnchors();
  if (!anchors.empty()) {
    names.push_back("scale_anchor_ml");
    for (int i = 0; i < reader.frame_count(); ++i) {
      const auto it = anchors.find(i);
      columns[i].push_back(it != anchors.end() ? std::to_string(it->second) : "");
    }
  }
  if (reader.has_truth()) {
    names.push_back("true_target_ml");
    for (int i = 0; i < reader.frame_count(); ++i)
      columns[i].push_back(std::to_string(reader.record(i).truth->target_ml));
  }
  // One more column, from a file of one row per frame (frames past its end are left empty).
  const auto add = [&](const std::string& name, const std::vector<double>& values) {
    names.push_back(name);
    for (int i = 0; i < reader.frame_count(); ++i)
      columns[i].push_back(i < static_cast<int>(values.size()) ? Shortest(values[i]) : "");
  };
  // A derived file that does not read is left out (the returned names say what is there), so that
  // one broken estimate does not stop the labels' volumes from being exported.
  try {
    if (fs::exists(GroundTruthPath(sequence)))
      add("groundtruth_ml", ReadGroundTruthVolumes(sequence));
  } catch (const InputError&) {
  }
  for (const std::string& estimates : EstimateNames(sequence)) {
    try {
      add("estimate_" + estimates + "_ml",
          ReadEstimatedVolumes(EstimatesPath(sequence, estimates)));
    } catch (const InputError&) {
    }
  }
  std::string text;
  for (std::size_t k = 0; k < names.size(); ++k)
    text += (k ? "," : "") + names[k];
  text += "\n";
  for (const auto& row : columns) {
    for (std::size_t k = 0; k < row.size(); ++k)
      text += (k ? "," : "") + row[k];
    text += "\n";
  }
  WriteFileAtomically(out, text);
  return names;
}

}  // namespace decant::dataset
