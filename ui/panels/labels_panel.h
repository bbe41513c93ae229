// Labelling corrections: a recorded sequence frame by frame, its liquid label over RGB, and the
// tools to fix it: brush and eraser (B, E; size with [ and ] or the wheel), copy the previous
// frame's label, per-stroke undo and redo (Ctrl+Z, Ctrl+Shift+Z), save (Ctrl+S). Corrections go
// to the sequence's label layer (labels_edited/), never over the thermal originals; unsaved work
// is autosaved every 20 s and offered back when the sequence is opened again.
#pragma once

#include <QWidget>
#include <map>
#include <memory>
#include <opencv2/core/mat.hpp>

class QLabel;
class QSlider;
class QSpinBox;
class QToolButton;
class QUndoStack;

namespace decant::dataset {
class LabelLayer;
class SequenceReader;
}  // namespace decant::dataset

namespace decant::ui {

class LabelCanvas;

class LabelsPanel : public QWidget {
  Q_OBJECT

 public:
  explicit LabelsPanel(QWidget* parent = nullptr);
  ~LabelsPanel() override;

  bool Open(const QString& directory);
  int currentFrame() const { return frame_; }
  int frameCount() const;
  LabelCanvas* canvas() const { return canvas_; }
  QUndoStack* undoStack() const { return undo_; }
  QLabel* status() const { return status_; }
  bool hasUnsavedChanges() const { return !dirty_.empty(); }
  // The label being edited for the current frame.
  cv::Mat currentLabel() const;

 public Q_SLOTS:
  void ShowFrame(int index);
  bool Save();
  void CopyPrevious();
  void Autosave();

 private:
  friend class StrokeCommand;
  void SetWorking(int frame, const cv::Mat& mask);
  void UpdateStatus();

  std::unique_ptr<dataset::SequenceReader> reader_;
  std::unique_ptr<dataset::LabelLayer> layer_;
  std::map<int, cv::Mat> dirty_;  // frame -> unsaved label
  std::map<int, int> strokes_;    // frame -> strokes since the last save
  LabelCanvas* canvas_;
  QSlider* slider_;
  QSpinBox* size_;
  QSlider* opacity_;
  QToolButton* brush_;
  QToolButton* eraser_;
  QLabel* status_;
  QUndoStack* undo_;
  int frame_ = -1;
};

}  // namespace decant::ui
