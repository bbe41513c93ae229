// Corrected liquid labels, kept as a layer beside a sequence's originals (labels/, from the
// thermal camera), never over them: labels_edited/NNNNNN.png (CV_8UC1, 0 or 255) and
// labels_edited/edits.jsonl, one line per save with when, which frame and what was done.
// Unsaved work goes to labels_edited/autosave/ so that it survives a crash. Scale readings a
// person adds or corrects ("anchors" for the ground truth) are kept there too, in
// labels_edited/scale_anchors.csv, never in frames.csv.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace decant::dataset {

// A label PNG as every reader takes it (the labels panel, groundtruth, estimate, export): 8-bit,
// one channel, and `expected` pixels when that is given (the RGB camera's size). Throws
// InputError naming the file, what it is and what was expected; an empty Mat when the file does
// not exist.
cv::Mat ReadLabel(const std::filesystem::path& file, cv::Size expected = {});

// Writes a label as ReadLabel takes it, atomically: 0 or 255 (any other non-zero value is stored
// as 255), at one bit a pixel, which reads back as the same 8-bit mask and decodes in about a
// third of the time of eight bits. Every writer of labels uses it: `label`, a pour's recording,
// the labels panel. Throws InputError for a mask that is not CV_8UC1 or a file that cannot be
// written.
void WriteLabel(const std::filesystem::path& file, const cv::Mat& mask);

class LabelLayer {
 public:
  // Throws InputError when `sequence` is not a directory. Labels are checked against the RGB
  // camera's size in the sequence's meta.json (when it can be read).
  explicit LabelLayer(std::filesystem::path sequence);

  // The thermal label (empty when the frame has none).
  cv::Mat Original(int frame) const;
  // The corrected label when there is one, else the original.
  cv::Mat Effective(int frame) const;
  bool IsEdited(int frame) const;
  std::vector<int> EditedFrames() const;
  // Writes the corrected label atomically and logs the edit. The mask must be CV_8UC1; any
  // non-zero value is stored as 255, so labels stay binary. Throws InputError otherwise.
  // Save, Autosave and SaveScaleAnchors refuse (InputError) a sequence deleted or moved since.
  void Save(int frame, const cv::Mat& mask, const std::string& what);

  // Crash insurance for unsaved work: written on a timer, read back on open, dropped on save.
  void Autosave(int frame, const cv::Mat& mask) const;
  std::vector<int> AutosavedFrames() const;
  cv::Mat Autosaved(int frame) const;
  void DropAutosave(int frame) const;

  // Frame -> ml. An anchor on a frame with a recorded scale reading replaces that reading.
  std::map<int, double> ScaleAnchors() const;
  // Replaces the anchors (atomically) and logs the change. Throws InputError for a volume above
  // 10000 ml, a negative or
  // non-finite volume or a negative frame.
  void SaveScaleAnchors(const std::map<int, double>& anchors, const std::string& what);

  const std::filesystem::path& dir() const { return dir_; }

 private:
  // Throws InputError when the sequence's meta.json is gone (deleted or moved while open).
  void RequireSequence() const;
  std::filesystem::path sequence_;
  std::filesystem::path dir_;  // labels_edited/
  cv::Size label_size_;        // the RGB camera's; empty when meta.json cannot say
};

class SequenceReader;

// The scale readings the ground truth is fitted to: the recorded ones (frames.csv), with a
// person's anchors added and replacing recorded readings on the same frames.
std::map<int, double> EffectiveScaleReadings(const SequenceReader& reader);

}  // namespace decant::dataset
