// Labelling corrections over a recorded sequence, as CVAT and labelme are used, with a video
// player's transport as in Foxglove. One time cursor drives every view: RGB with the liquid label
// over it (the canvas being edited), the thermal image, the depth image and the volume plot.
// Zoom (Ctrl+wheel) and pan (middle or right drag) are linked across the image views; hovering
// reads out the pixel's RGB, label, depth and temperature.
//
// Tools: brush and eraser (B, E; radius with [ and ] or the wheel), polygon (P), flood fill with a
// tolerance (F; Shift-click removes), copy the previous frame's label, carry the current label
// forward over a frame range, and re-run the thermal threshold with an offset over a frame range.
// Every edit is one undo step (Ctrl+Z, Ctrl+Shift+Z). N and Shift+N jump to the next and previous
// frame that needs review: edited, without a thermal label, where the label's area jumps, or where
// the ground truth and an estimate disagree.
//
// Volumes: add or change scale readings ("anchors", in the label layer) at the cursor and re-run
// the Viterbi ground truth with them.
//
// Corrections go to the sequence's label layer (labels_edited/), never over the thermal
// originals; Ctrl+S saves; unsaved work is autosaved every 20 s and offered back when the sequence
// is opened again. Export writes COCO, index masks and a volumes CSV for other tools.
//
// The long jobs (re-threshold, propose, the ground truth, finding the frames to review) run in
// the background, one at a time (JobRunner), with a progress bar and Cancel; editing waits until
// they end. A job reads copies (the sequence, the unsaved labels of its frames) and its result is
// applied in one step, one undo step for labels; a cancelled job changes nothing.
#pragma once

#include <QWidget>
#include <map>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "ui/workers/job_runner.h"

class QAction;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSlider;
class QSpinBox;
class QTimer;
class QToolButton;
class QUndoStack;

namespace decant::dataset {
class LabelLayer;
class SequenceReader;
}  // namespace decant::dataset

namespace decant::eval {
class SequenceContext;
}

namespace decant::ui {

class ImageView;
class LabelCanvas;
class VolumeChart;
struct VolumeSeries;

class LabelsPanel : public QWidget {
  Q_OBJECT

 public:
  explicit LabelsPanel(QWidget* parent = nullptr);
  ~LabelsPanel() override;

  bool Open(const QString& directory);
  int currentFrame() const { return frame_; }
  int frameCount() const;
  LabelCanvas* canvas() const { return canvas_; }
  ImageView* thermalView() const { return thermal_view_; }
  ImageView* depthView() const { return depth_view_; }
  VolumeChart* volumeChart() const { return chart_; }
  QUndoStack* undoStack() const { return undo_; }
  QLabel* status() const { return status_; }
  QLabel* readout() const { return readout_; }
  QSpinBox* rangeEnd() const { return range_end_; }
  QDoubleSpinBox* thresholdOffset() const { return offset_; }
  QDoubleSpinBox* anchorMl() const { return anchor_ml_; }
  QComboBox* speed() const { return speed_; }
  QComboBox* detectorChoice() const { return detector_; }
  bool playing() const;
  bool hasUnsavedChanges() const { return !dirty_.empty() || anchors_dirty_; }
  // The label being edited for the current frame.
  cv::Mat currentLabel() const;
  // The label a frame has now: unsaved work, else the corrected, else the thermal one.
  cv::Mat WorkingLabel(int frame) const;
  // Scale anchors as they stand (unsaved ones included), frame -> ml.
  const std::map<int, double>& anchors() const { return anchors_; }
  // Why frames need review: frame -> reason (edited frames included as they are now). Finds the
  // reasons that do not change with edits first, if need be, and waits for that (see jobs()).
  std::map<int, QString> ReviewFrames();

  // The background jobs, one at a time; its Wait() runs the event loop until they end.
  JobRunner* jobs() const { return jobs_; }
  QProgressBar* jobProgress() const { return job_bar_; }
  QPushButton* cancelButton() const { return job_cancel_; }
  // The buttons' way: start the job and return at once; false (reason in the status) if it
  // cannot start. The slots of the same names below start it and wait for its end (for scripts
  // and tests), returning whether it ended applied.
  bool StartRethreshold();
  bool StartProposeFromDetector(const QString& model_dir = QString());
  bool StartRerunGroundTruth();

 public Q_SLOTS:
  void ShowFrame(int index);
  bool Save();
  void CopyPrevious();
  // Copies the current frame's label to every frame after it up to rangeEnd().
  void CarryForward();
  // Relabels the frames from the cursor to rangeEnd() from the thermal camera, with the
  // threshold moved by thresholdOffset() degrees, as one undo step; false (reason in the status)
  // if it cannot, or was cancelled.
  bool Rethreshold();
  // Proposes labels from the chosen colour detector (detectorChoice()) over the frames from the
  // cursor to rangeEnd(), P(liquid) >= 0.5, as one undo step; false (reason in the status) if it
  // cannot, or was cancelled. `model_dir` (optional) overrides the chooser.
  bool ProposeFromDetector(const QString& model_dir = QString());
  // Adds (or changes) the scale anchor at the cursor to anchorMl(); removes it.
  void SetAnchor();
  void RemoveAnchor();
  // Saves, then recomputes groundtruth.csv with the anchors and redraws the plot.
  bool RerunGroundTruth();
  // Writes DIR/labels_coco.json, DIR/masks/ and DIR/volumes.csv.
  bool Export(const QString& directory);
  // Jump to the next (previous) frame to review; the first time, once the reasons are found in
  // the background.
  void NextReview();
  void PreviousReview();
  void TogglePlay();
  void StepForward();
  void StepBack();
  void Autosave();

 private:
  friend class StrokeCommand;
  friend class FramesCommand;
  friend class AnchorsCommand;
  void SetWorking(int frame, const cv::Mat& mask);
  void SetWorkingFrames(const std::map<int, cv::Mat>& masks);
  void SetAnchors(const std::map<int, double>& anchors);
  void UpdateStatus();
  void UpdateChart();
  void Readout(int x, int y);
  void JumpToReview(int direction);
  std::map<int, QString> CurrentReview() const;
  // Finds the reasons to review that do not change with edits, then jumps (direction +1 or -1;
  // 0: no jump).
  bool StartReviewScan(int direction);
  // True, with what is running in the status, while a job runs.
  bool RefuseWhileBusy();
  bool StartJob(const QString& title, JobRunner::Job job, JobRunner::Failed failed);
  void SetBusy(bool busy);
  // Applies a job's labels over many frames as one undo step.
  void ApplyFrames(std::map<int, cv::Mat> before, std::map<int, cv::Mat> after, const QString& log,
                   const QString& step);

  std::unique_ptr<dataset::SequenceReader> reader_;
  std::unique_ptr<dataset::LabelLayer> layer_;
  // Made by the first job that needs it (locating the container), then shared, read-only, with
  // the jobs that follow.
  std::shared_ptr<const eval::SequenceContext> context_;
  std::unique_ptr<VolumeSeries> series_;
  std::map<int, cv::Mat> dirty_;  // frame -> unsaved label
  std::map<int, int> strokes_;    // frame -> edits since the last save
  std::map<int, QString> what_;   // frame -> what the last bulk edit was, for the log
  std::map<int, double> anchors_;
  bool anchors_dirty_ = false;
  std::map<int, QString> review_static_;  // reasons that do not change with edits
  bool review_ready_ = false;
  cv::Mat rgb_, depth_, thermal_;  // of the current frame, for read-outs
  LabelCanvas* canvas_;
  ImageView* thermal_view_;
  ImageView* depth_view_;
  VolumeChart* chart_;
  QSlider* slider_;
  QSpinBox* size_;
  QSpinBox* tolerance_;
  QSlider* opacity_;
  QToolButton* brush_;
  QToolButton* eraser_;
  QToolButton* polygon_;
  QToolButton* flood_;
  QSpinBox* range_end_;
  QDoubleSpinBox* offset_;
  QDoubleSpinBox* anchor_ml_;
  QPushButton* play_;
  QComboBox* speed_;
  QComboBox* detector_;
  QTimer* timer_;
  QLabel* status_;
  QLabel* readout_;
  QUndoStack* undo_;
  QAction* undo_action_ = nullptr;
  QAction* redo_action_ = nullptr;
  QAction* save_action_ = nullptr;
  QPushButton* propose_ = nullptr;
  std::vector<QWidget*> editing_;  // disabled while a job runs
  JobRunner* jobs_;
  QWidget* job_row_;
  QLabel* job_text_;
  QProgressBar* job_bar_;
  QPushButton* job_cancel_;
  int frame_ = -1;
};

}  // namespace decant::ui
