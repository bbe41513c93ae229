// Labels and volumes out of Decant, for other tools: COCO (one "liquid" category; each frame's
// effective label, corrections included, as uncompressed RLE), index masks (PNG, 0 background,
// 1 liquid, as CVAT and labelme read them), and one CSV of every volume column a sequence has.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

namespace decant::dataset {

// COCO's uncompressed RLE of a mask (non-zero = set): run lengths in column-major order,
// starting with a run of zeros; {"size": [h, w], "counts": [...]}.
nlohmann::json EncodeCocoRle(const cv::Mat& mask);
cv::Mat DecodeCocoRle(const nlohmann::json& rle);  // CV_8UC1, 0 or 255; throws InputError

struct LabelExportResult {
  int frames = 0;            // frames with a label
  int corrected_frames = 0;  // of them, from the correction layer
};

// Writes a COCO file for every frame that has a label. Throws InputError when none has.
LabelExportResult ExportCoco(const std::filesystem::path& sequence,
                             const std::filesystem::path& out);
// Writes DIR/NNNNNN.png index masks.
LabelExportResult ExportIndexMasks(const std::filesystem::path& sequence,
                                   const std::filesystem::path& dir);
// index, time_s, then whichever the sequence has: scale_ml, scale_anchor_ml, true_target_ml,
// groundtruth_ml and one column per estimates/<method>.csv (estimate_<method>_ml). Returns the
// column names.
std::vector<std::string> ExportVolumesCsv(const std::filesystem::path& sequence,
                                          const std::filesystem::path& out);

}  // namespace decant::dataset
