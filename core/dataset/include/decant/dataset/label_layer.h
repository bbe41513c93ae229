// Corrected liquid labels, kept as a layer beside a sequence's originals (labels/, from the
// thermal camera), never over them: labels_edited/NNNNNN.png (CV_8UC1, 0 or 255) and
// labels_edited/edits.jsonl, one line per save with when, which frame and what was done.
// Unsaved work goes to labels_edited/autosave/ so that it survives a crash.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace decant::dataset {

class LabelLayer {
 public:
  // Throws InputError when `sequence` is not a directory.
  explicit LabelLayer(std::filesystem::path sequence);

  // The thermal label (empty when the frame has none).
  cv::Mat Original(int frame) const;
  // The corrected label when there is one, else the original.
  cv::Mat Effective(int frame) const;
  bool IsEdited(int frame) const;
  std::vector<int> EditedFrames() const;
  // Writes the corrected label atomically and logs the edit. The mask must be CV_8UC1; any
  // non-zero value is stored as 255, so labels stay binary. Throws InputError otherwise.
  void Save(int frame, const cv::Mat& mask, const std::string& what);

  // Crash insurance for unsaved work: written on a timer, read back on open, dropped on save.
  void Autosave(int frame, const cv::Mat& mask) const;
  std::vector<int> AutosavedFrames() const;
  cv::Mat Autosaved(int frame) const;
  void DropAutosave(int frame) const;

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path sequence_;
  std::filesystem::path dir_;  // labels_edited/
};

}  // namespace decant::dataset
