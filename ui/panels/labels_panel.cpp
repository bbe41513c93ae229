#include "ui/panels/labels_panel.h"

#include <QAction>
#include <QButtonGroup>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSlider>
#include <QSpinBox>
#include <QSplitter>
#include <QTimer>
#include <QToolButton>
#include <QUndoCommand>
#include <QUndoStack>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/base/staged_output.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/label_export.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/detection.h"
#include "decant/eval/pipeline.h"
#include "decant/learning/network_detector.h"
#include "decant/sensors/image_file.h"
#include "decant/sensors/thermal_image.h"
#include "ui/conversions.h"
#include "ui/models/detector_models.h"
#include "ui/models/volume_series.h"
#include "ui/widgets/image_view.h"
#include "ui/widgets/label_canvas.h"
#include "ui/widgets/volume_chart.h"

namespace decant::ui {

// One edit (a stroke, a fill, a copy) on one frame: the label before and after.
class StrokeCommand : public QUndoCommand {
 public:
  StrokeCommand(LabelsPanel* panel, int frame, cv::Mat before, cv::Mat after, const QString& what)
      : QUndoCommand(what),
        panel_(panel),
        frame_(frame),
        before_(std::move(before)),
        after_(std::move(after)) {}
  void undo() override { panel_->SetWorking(frame_, before_); }
  void redo() override { panel_->SetWorking(frame_, after_); }

 private:
  LabelsPanel* panel_;
  int frame_;
  cv::Mat before_, after_;
};

// One edit over many frames (carry forward, re-threshold), undone as one.
class FramesCommand : public QUndoCommand {
 public:
  FramesCommand(LabelsPanel* panel, std::map<int, cv::Mat> before, std::map<int, cv::Mat> after,
                const QString& what)
      : QUndoCommand(what), panel_(panel), before_(std::move(before)), after_(std::move(after)) {}
  void undo() override { panel_->SetWorkingFrames(before_); }
  void redo() override { panel_->SetWorkingFrames(after_); }

 private:
  LabelsPanel* panel_;
  std::map<int, cv::Mat> before_, after_;
};

class AnchorsCommand : public QUndoCommand {
 public:
  AnchorsCommand(LabelsPanel* panel, std::map<int, double> before, std::map<int, double> after,
                 const QString& what)
      : QUndoCommand(what), panel_(panel), before_(std::move(before)), after_(std::move(after)) {}
  void undo() override { panel_->SetAnchors(before_); }
  void redo() override { panel_->SetAnchors(after_); }

 private:
  LabelsPanel* panel_;
  std::map<int, double> before_, after_;
};

namespace {

QToolButton* Tool(QWidget* parent, const QString& text, Qt::Key key, const QString& tip) {
  auto* b = new QToolButton(parent);
  b->setText(text);
  b->setCheckable(true);
  b->setShortcut(key);
  b->setToolTip(tip);
  return b;
}

constexpr double kDisagreeMl = 25.0;  // ground truth vs estimate, for review

// What a job reads in place of the panel: the sequence as opened, the located container once a
// job has made it, and deep copies of the unsaved labels of the frames it covers. Editing waits
// while a job runs, so these are what the panel has when the job's result is applied.
struct Snapshot {
  dataset::SequenceReader reader;
  std::shared_ptr<const eval::SequenceContext> context;
  std::map<int, cv::Mat> dirty;

  // Made on the worker thread by the first job that needs it (it locates the container).
  std::shared_ptr<const eval::SequenceContext> Context() {
    if (!context)
      context = std::make_shared<const eval::SequenceContext>(
          reader.dir(), eval::SequenceContainer(reader, FindResourceDir()));
    return context;
  }
  // The frame's label as LabelsPanel::WorkingLabel had it; zeros of `size` where it has none.
  cv::Mat Before(const dataset::LabelLayer& layer, int frame, cv::Size size) const {
    const auto it = dirty.find(frame);
    cv::Mat label = it != dirty.end() ? it->second.clone() : layer.Effective(frame);
    return label.empty() ? cv::Mat::zeros(size, CV_8UC1) : label;
  }
};

Snapshot Take(const dataset::SequenceReader& reader,
              std::shared_ptr<const eval::SequenceContext> context,
              const std::map<int, cv::Mat>& dirty, int first, int last) {
  Snapshot s{reader, std::move(context), {}};
  for (auto it = dirty.lower_bound(first); it != dirty.end() && it->first <= last; ++it)
    s.dirty[it->first] = it->second.clone();
  return s;
}

}  // namespace

LabelsPanel::LabelsPanel(QWidget* parent)
    : QWidget(parent),
      series_(std::make_unique<VolumeSeries>()),
      canvas_(new LabelCanvas(this)),
      thermal_view_(new ImageView(this)),
      depth_view_(new ImageView(this)),
      chart_(new VolumeChart(this)),
      slider_(new QSlider(Qt::Horizontal, this)),
      size_(new QSpinBox(this)),
      tolerance_(new QSpinBox(this)),
      opacity_(new QSlider(Qt::Horizontal, this)),
      brush_(Tool(this, tr("Brush (B)"), Qt::Key_B, tr("Paint liquid; [ ] or the wheel: size"))),
      eraser_(Tool(this, tr("Eraser (E)"), Qt::Key_E, tr("Erase liquid"))),
      polygon_(Tool(this, tr("Polygon (P)"), Qt::Key_P,
                    tr("Click the corners; double-click, Enter or the first corner fills; "
                       "Backspace takes a corner back; right-click drops it"))),
      flood_(Tool(this, tr("Flood fill (F)"), Qt::Key_F,
                  tr("Fill the region of similar colour; Shift-click removes it"))),
      range_end_(new QSpinBox(this)),
      offset_(new QDoubleSpinBox(this)),
      anchor_ml_(new QDoubleSpinBox(this)),
      play_(new QPushButton(tr("Play"), this)),
      speed_(new QComboBox(this)),
      detector_(new QComboBox(this)),
      timer_(new QTimer(this)),
      status_(new QLabel(this)),
      readout_(new QLabel(this)),
      undo_(new QUndoStack(this)),
      jobs_(new JobRunner(this)),
      job_row_(new QWidget(this)),
      job_text_(new QLabel(this)),
      job_bar_(new QProgressBar(this)),
      job_cancel_(new QPushButton(tr("Cancel"), this)) {
  undo_->setUndoLimit(0);  // a deep history: every edit since the sequence was opened
  brush_->setChecked(true);
  auto* tools = new QButtonGroup(this);
  for (auto* b : {brush_, eraser_, polygon_, flood_})
    tools->addButton(b);
  size_->setRange(1, 100);
  size_->setValue(canvas_->brushRadius());
  size_->setPrefix(tr("radius "));
  size_->setSuffix(tr(" px"));
  tolerance_->setRange(0, 255);
  tolerance_->setValue(canvas_->floodTolerance());
  tolerance_->setPrefix(tr("tolerance "));
  opacity_->setRange(0, 100);
  opacity_->setValue(50);
  opacity_->setMaximumWidth(120);
  opacity_->setToolTip(tr("Label opacity"));
  range_end_->setPrefix(tr("to frame "));
  range_end_->setToolTip(tr("Carry forward and re-threshold act from the cursor to this frame"));
  offset_->setRange(-20.0, 20.0);
  offset_->setSingleStep(0.5);
  offset_->setSuffix(tr(" °C"));
  offset_->setToolTip(tr("Moves the thermal threshold: positive labels less, negative more"));
  anchor_ml_->setRange(0.0, 5000.0);
  anchor_ml_->setDecimals(1);
  anchor_ml_->setSuffix(tr(" ml"));
  for (const auto& [label, factor] : std::vector<std::pair<QString, double>>{{tr("0.25x"), 0.25},
                                                                             {tr("0.5x"), 0.5},
                                                                             {tr("1x"), 1.0},
                                                                             {tr("2x"), 2.0},
                                                                             {tr("4x"), 4.0}})
    speed_->addItem(label, factor);
  speed_->setCurrentIndex(2);
  for (ImageView* v : {thermal_view_, depth_view_})
    v->setMinimumSize(200, 150);
  readout_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  status_->setWordWrap(true);

  auto* copy = new QPushButton(tr("Copy previous"), this);
  copy->setToolTip(tr("Start from the previous frame's label"));
  auto* carry = new QPushButton(tr("Carry forward"), this);
  carry->setToolTip(tr("Copy this frame's label to every frame up to the range's end"));
  auto* rethreshold = new QPushButton(tr("Re-threshold"), this);
  rethreshold->setToolTip(
      tr("Label the frames from the cursor to the range's end again from the thermal camera, "
         "with the threshold moved by the offset"));
  auto* save = new QPushButton(tr("Save"), this);
  auto* undo_button = new QPushButton(tr("Undo"), this);
  auto* redo_button = new QPushButton(tr("Redo"), this);
  auto* export_button = new QPushButton(tr("Export..."), this);
  export_button->setToolTip(tr("COCO RLE, index masks and a volumes CSV, for other tools"));
  auto* back = new QPushButton(tr("<"), this);
  back->setToolTip(tr("Previous frame (Left)"));
  auto* forward = new QPushButton(tr(">"), this);
  forward->setToolTip(tr("Next frame (Right)"));
  auto* prev_review = new QPushButton(tr("<< Review"), this);
  prev_review->setToolTip(tr("Previous frame to review (Shift+N)"));
  auto* next_review = new QPushButton(tr("Review >>"), this);
  next_review->setToolTip(
      tr("Next frame to review (N): edited, no thermal label, the label's area jumps, or ground "
         "truth and estimate differ by more than %1 ml")
          .arg(kDisagreeMl));
  auto* propose = propose_ = new QPushButton(tr("Propose from detector"), this);
  propose->setToolTip(
      tr("Labels from a colour network over the frames from here to \"to frame\" (one undo "
         "step)"));
  for (const DetectorModel& m : ShippedDetectors())
    detector_->addItem(m.label, m.dir);
  detector_->setToolTip(tr("The colour detector that proposes labels"));
  propose->setEnabled(detector_->count() > 0);
  auto* set_anchor = new QPushButton(tr("Set anchor"), this);
  set_anchor->setToolTip(tr("A scale reading at this frame, for the ground truth"));
  auto* remove_anchor = new QPushButton(tr("Remove anchor"), this);
  auto* rerun = new QPushButton(tr("Re-run ground truth"), this);
  rerun->setToolTip(tr("Save, then the Viterbi ground truth again with the anchors"));

  auto* edit_bar = new QHBoxLayout;
  for (QWidget* w :
       std::initializer_list<QWidget*>{brush_, eraser_, polygon_, flood_, size_, tolerance_})
    edit_bar->addWidget(w);
  edit_bar->addWidget(new QLabel(tr("Opacity"), this));
  edit_bar->addWidget(opacity_);
  edit_bar->addStretch(1);
  for (QWidget* w : {undo_button, redo_button, save, export_button})
    edit_bar->addWidget(w);
  auto* frames_bar = new QHBoxLayout;
  for (QWidget* w : std::initializer_list<QWidget*>{copy, carry, rethreshold, offset_, range_end_,
                                                    propose, detector_})
    frames_bar->addWidget(w);
  frames_bar->addStretch(1);
  auto* transport = new QHBoxLayout;
  for (QWidget* w :
       std::initializer_list<QWidget*>{prev_review, back, play_, forward, next_review, speed_})
    transport->addWidget(w);
  transport->addWidget(slider_, 1);
  auto* anchor_bar = new QHBoxLayout;
  anchor_bar->addWidget(new QLabel(tr("Scale anchor"), this));
  anchor_bar->addWidget(anchor_ml_);
  anchor_bar->addWidget(set_anchor);
  anchor_bar->addWidget(remove_anchor);
  anchor_bar->addWidget(rerun);
  anchor_bar->addStretch(1);

  auto* side = new QWidget(this);
  auto* side_layout = new QVBoxLayout(side);
  side_layout->setContentsMargins(0, 0, 0, 0);
  side_layout->addWidget(thermal_view_, 1);
  side_layout->addWidget(depth_view_, 1);
  auto* views = new QSplitter(Qt::Horizontal, this);
  views->addWidget(canvas_);
  views->addWidget(side);
  views->setStretchFactor(0, 3);
  views->setStretchFactor(1, 1);
  auto* plot = new QWidget(this);
  auto* plot_layout = new QVBoxLayout(plot);
  plot_layout->setContentsMargins(0, 0, 0, 0);
  plot_layout->addWidget(chart_, 1);
  plot_layout->addLayout(anchor_bar);
  auto* vertical = new QSplitter(Qt::Vertical, this);
  vertical->addWidget(views);
  vertical->addWidget(plot);
  vertical->setStretchFactor(0, 3);
  vertical->setStretchFactor(1, 1);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(edit_bar);
  layout->addLayout(frames_bar);
  layout->addWidget(vertical, 1);
  layout->addLayout(transport);
  layout->addWidget(readout_);
  auto* job_layout = new QHBoxLayout(job_row_);
  job_layout->setContentsMargins(0, 0, 0, 0);
  job_layout->addWidget(job_text_);
  job_layout->addWidget(job_bar_, 1);
  job_layout->addWidget(job_cancel_);
  job_cancel_->setToolTip(tr("Stop the job; nothing it did is applied"));
  job_row_->hide();
  layout->addWidget(job_row_);
  layout->addWidget(status_);

  auto* undo_action = undo_action_ = undo_->createUndoAction(this);
  undo_action->setShortcut(QKeySequence::Undo);
  auto* redo_action = redo_action_ = undo_->createRedoAction(this);
  redo_action->setShortcuts({QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_Z), QKeySequence::Redo});
  auto* save_action = save_action_ = new QAction(tr("Save labels"), this);
  save_action->setShortcut(QKeySequence::Save);
  auto* bigger = new QAction(this);
  bigger->setShortcut(Qt::Key_BracketRight);
  auto* smaller = new QAction(this);
  smaller->setShortcut(Qt::Key_BracketLeft);
  auto* next_action = new QAction(this);
  next_action->setShortcut(Qt::Key_N);
  auto* prev_action = new QAction(this);
  prev_action->setShortcut(QKeySequence(Qt::SHIFT | Qt::Key_N));
  auto* play_action = new QAction(this);
  play_action->setShortcut(Qt::Key_Space);
  auto* right_action = new QAction(this);
  right_action->setShortcut(Qt::Key_Right);
  auto* left_action = new QAction(this);
  left_action->setShortcut(Qt::Key_Left);
  for (auto* a : {undo_action, redo_action, save_action, bigger, smaller, next_action, prev_action,
                  play_action, right_action, left_action}) {
    a->setShortcutContext(Qt::WidgetWithChildrenShortcut);
    addAction(a);
  }
  connect(bigger, &QAction::triggered, this, [this] { size_->setValue(size_->value() + 1); });
  connect(smaller, &QAction::triggered, this, [this] { size_->setValue(size_->value() - 1); });
  connect(next_action, &QAction::triggered, this, &LabelsPanel::NextReview);
  connect(prev_action, &QAction::triggered, this, &LabelsPanel::PreviousReview);
  connect(play_action, &QAction::triggered, this, &LabelsPanel::TogglePlay);
  connect(right_action, &QAction::triggered, this, &LabelsPanel::StepForward);
  connect(left_action, &QAction::triggered, this, &LabelsPanel::StepBack);
  connect(save_action, &QAction::triggered, this, &LabelsPanel::Save);
  connect(undo_button, &QPushButton::clicked, undo_, &QUndoStack::undo);
  connect(redo_button, &QPushButton::clicked, undo_, &QUndoStack::redo);
  connect(save, &QPushButton::clicked, this, &LabelsPanel::Save);
  connect(copy, &QPushButton::clicked, this, &LabelsPanel::CopyPrevious);
  connect(carry, &QPushButton::clicked, this, &LabelsPanel::CarryForward);
  connect(rethreshold, &QPushButton::clicked, this, &LabelsPanel::StartRethreshold);
  connect(propose, &QPushButton::clicked, this, [this] { StartProposeFromDetector(); });
  connect(set_anchor, &QPushButton::clicked, this, &LabelsPanel::SetAnchor);
  connect(remove_anchor, &QPushButton::clicked, this, &LabelsPanel::RemoveAnchor);
  connect(rerun, &QPushButton::clicked, this, &LabelsPanel::StartRerunGroundTruth);
  connect(export_button, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Export labels and volumes to"));
    if (!dir.isEmpty()) Export(dir);
  });
  connect(back, &QPushButton::clicked, this, &LabelsPanel::StepBack);
  connect(forward, &QPushButton::clicked, this, &LabelsPanel::StepForward);
  connect(play_, &QPushButton::clicked, this, &LabelsPanel::TogglePlay);
  connect(next_review, &QPushButton::clicked, this, &LabelsPanel::NextReview);
  connect(prev_review, &QPushButton::clicked, this, &LabelsPanel::PreviousReview);
  connect(timer_, &QTimer::timeout, this, &LabelsPanel::StepForward);
  connect(speed_, &QComboBox::currentIndexChanged, this, [this] {
    if (playing()) {
      TogglePlay();
      TogglePlay();
    }
  });
  const std::pair<QToolButton*, LabelCanvas::Tool> tool_of[] = {
      {brush_, LabelCanvas::Tool::kBrush},
      {eraser_, LabelCanvas::Tool::kEraser},
      {polygon_, LabelCanvas::Tool::kPolygon},
      {flood_, LabelCanvas::Tool::kFlood}};
  for (const auto& [button, tool] : tool_of) {
    connect(button, &QToolButton::toggled, this, [this, tool = tool](bool on) {
      if (on) canvas_->SetTool(tool);
    });
  }
  connect(size_, &QSpinBox::valueChanged, canvas_, &LabelCanvas::SetBrushRadius);
  connect(tolerance_, &QSpinBox::valueChanged, canvas_, &LabelCanvas::SetFloodTolerance);
  connect(opacity_, &QSlider::valueChanged, this,
          [this](int v) { canvas_->SetOpacity(v / 100.0); });
  connect(slider_, &QSlider::valueChanged, this, &LabelsPanel::ShowFrame);
  connect(chart_, &VolumeChart::timeClicked, this, [this](double t) {
    if (reader_) ShowFrame(reader_->FrameAtTime(t));
  });
  connect(canvas_, &LabelCanvas::strokeFinished, this,
          [this](const cv::Mat& before, const cv::Mat& after) {
            static const char* names[] = {"brush stroke", "eraser stroke", "polygon fill",
                                          "flood fill"};
            ++strokes_[frame_];
            undo_->push(new StrokeCommand(this, frame_, before, after,
                                          tr(names[static_cast<int>(canvas_->tool())])));
          });
  connect(canvas_, &LabelCanvas::hovered, this, &LabelsPanel::Readout);
  // One viewport for every image view.
  connect(canvas_, &LabelCanvas::viewportChanged, thermal_view_, &ImageView::SetViewport);
  connect(canvas_, &LabelCanvas::viewportChanged, depth_view_, &ImageView::SetViewport);
  connect(thermal_view_, &ImageView::viewportChanged, canvas_, &LabelCanvas::SetViewport);
  connect(depth_view_, &ImageView::viewportChanged, canvas_, &LabelCanvas::SetViewport);
  connect(depth_view_, &ImageView::hovered, this, &LabelsPanel::Readout);
  connect(thermal_view_, &ImageView::hovered, this, [this](int x, int y) {
    if (!reader_ || thermal_.empty()) return;
    const double c = reader_->meta().thermal_scale.ToCelsius(thermal_.at<std::uint16_t>(y, x));
    readout_->setText(tr("thermal (%1, %2): %3 counts, %4 °C")
                          .arg(x)
                          .arg(y)
                          .arg(thermal_.at<std::uint16_t>(y, x))
                          .arg(c, 0, 'f', 2));
  });
  // While a job runs, nothing may edit the labels or the anchors it read.
  editing_ = {canvas_,    copy,       carry,         rethreshold, offset_,     range_end_,
              propose,    detector_,  save,          undo_button, redo_button, export_button,
              anchor_ml_, set_anchor, remove_anchor, rerun};
  connect(job_cancel_, &QPushButton::clicked, jobs_, &JobRunner::Cancel);
  connect(jobs_, &JobRunner::started, this, [this](const QString& title) {
    job_text_->setText(title);
    job_bar_->setRange(0, 0);  // busy until the first report
    SetBusy(true);
  });
  connect(jobs_, &JobRunner::progress, this, [this](int done, int total, const QString& message) {
    job_bar_->setRange(0, total);
    job_bar_->setValue(done);
    if (!message.isEmpty()) job_text_->setText(message);
  });
  connect(jobs_, &JobRunner::finished, this, [this](bool, bool cancelled, const QString&) {
    SetBusy(jobs_->running());
    if (!cancelled) return;
    // A ground truth cancelled after it was written is shown; the other jobs write nothing.
    UpdateChart();
    status_->setText(tr("%1: cancelled, nothing applied.").arg(jobs_->title()));
  });
  auto* autosave = new QTimer(this);
  autosave->setInterval(20000);
  connect(autosave, &QTimer::timeout, this, &LabelsPanel::Autosave);
  autosave->start();
  status_->setText(
      tr("Open a sequence (File > Open sequence, or from the Dataset panel) to "
         "correct its labels."));
}

LabelsPanel::~LabelsPanel() {
  const QSignalBlocker quiet(jobs_);
  jobs_->Stop();
}

void LabelsPanel::SetBusy(bool busy) {
  job_row_->setVisible(busy);
  for (QWidget* w : editing_)
    w->setEnabled(!busy);
  propose_->setEnabled(!busy && detector_->count() > 0);
  undo_action_->setEnabled(!busy && undo_->canUndo());
  redo_action_->setEnabled(!busy && undo_->canRedo());
  save_action_->setEnabled(!busy);
}

bool LabelsPanel::RefuseWhileBusy() {
  if (!jobs_->running()) return false;
  status_->setText(tr("%1 is running: wait for it, or cancel it.").arg(jobs_->title()));
  return true;
}

bool LabelsPanel::StartJob(const QString& title, JobRunner::Job job, JobRunner::Failed failed) {
  return !RefuseWhileBusy() && jobs_->Start(title, std::move(job), std::move(failed));
}

void LabelsPanel::ApplyFrames(std::map<int, cv::Mat> before, std::map<int, cv::Mat> after,
                              const QString& log, const QString& step) {
  for (const auto& [frame, mask] : after) {
    ++strokes_[frame];
    what_[frame] = log;
  }
  undo_->push(new FramesCommand(this, std::move(before), std::move(after), step));
}

int LabelsPanel::frameCount() const {
  return reader_ ? reader_->frame_count() : 0;
}

bool LabelsPanel::playing() const {
  return timer_->isActive();
}

bool LabelsPanel::Open(const QString& directory) {
  std::unique_ptr<dataset::SequenceReader> reader;
  std::unique_ptr<dataset::LabelLayer> layer;
  std::map<int, double> anchors;
  try {
    reader = std::make_unique<dataset::SequenceReader>(directory.toStdString());
    layer = std::make_unique<dataset::LabelLayer>(directory.toStdString());
    anchors = layer->ScaleAnchors();
  } catch (const std::exception& e) {
    status_->setText(tr("Cannot open %1: %2").arg(directory, QString::fromStdString(e.what())));
    return false;
  }
  jobs_->Stop();  // a job on the sequence open until now: nothing of it is applied
  anchors_ = std::move(anchors);
  reader_ = std::move(reader);
  layer_ = std::move(layer);
  context_.reset();
  dirty_.clear();
  strokes_.clear();
  what_.clear();
  anchors_dirty_ = false;
  review_static_.clear();
  review_ready_ = false;
  undo_->clear();
  if (timer_->isActive()) TogglePlay();
  // Work that was not saved last time, back from the autosave.
  for (int f : layer_->AutosavedFrames())
    dirty_[f] = layer_->Autosaved(f);
  frame_ = -1;
  const int last = std::max(0, reader_->frame_count() - 1);
  range_end_->setRange(0, last);
  range_end_->setValue(last);
  UpdateChart();
  slider_->setRange(0, last);
  slider_->setValue(0);
  ShowFrame(0);
  return true;
}

void LabelsPanel::UpdateChart() {
  if (!reader_) return;
  try {
    *series_ = LoadVolumeSeries(reader_->dir());
  } catch (const InputError& e) {
    *series_ = VolumeSeries{};
    status_->setText(ToQString(e.what()));
  }
  std::vector<std::pair<double, double>> anchors;
  for (const auto& [frame, ml] : anchors_) {
    if (frame < reader_->frame_count()) anchors.emplace_back(reader_->record(frame).time_s, ml);
  }
  chart_->SetSeries(*series_, anchors);
  if (frame_ >= 0) chart_->SetCursor(reader_->record(frame_).time_s);
}

cv::Mat LabelsPanel::currentLabel() const {
  return canvas_->label().clone();
}

cv::Mat LabelsPanel::WorkingLabel(int frame) const {
  const auto it = dirty_.find(frame);
  if (it != dirty_.end()) return it->second;
  return layer_ ? layer_->Effective(frame) : cv::Mat();
}

void LabelsPanel::SetWorking(int frame, const cv::Mat& mask) {
  dirty_[frame] = mask.clone();
  if (frame != frame_) {
    slider_->setValue(frame);
  } else {
    canvas_->SetLabel(mask);
  }
  UpdateStatus();
}

void LabelsPanel::SetWorkingFrames(const std::map<int, cv::Mat>& masks) {
  for (const auto& [frame, mask] : masks)
    dirty_[frame] = mask.clone();
  const auto it = masks.find(frame_);
  if (it != masks.end()) canvas_->SetLabel(it->second);
  UpdateStatus();
}

void LabelsPanel::SetAnchors(const std::map<int, double>& anchors) {
  anchors_ = anchors;
  anchors_dirty_ = true;
  UpdateChart();
  UpdateStatus();
}

void LabelsPanel::ShowFrame(int index) {
  if (!reader_ || index < 0 || index >= reader_->frame_count()) return;
  frame_ = index;
  if (slider_->value() != index) slider_->setValue(index);
  try {
    const sensors::Frame f =
        reader_->ReadFrame(index, dataset::kRgb | dataset::kDepth | dataset::kThermal);
    rgb_ = f.rgb;
    depth_ = f.depth_mm;
    thermal_ = f.thermal;
    canvas_->SetImage(f.rgb);
    canvas_->SetLabel(WorkingLabel(index));
    double lo = 0, hi = 0;
    if (f.thermal.empty()) {  // a colour-only rig
      thermal_view_->SetPlaceholder(tr("no thermal camera"));
    } else {
      thermal_view_->SetImage(
          ToQImage(sensors::ColouriseThermal(f.thermal, reader_->meta().thermal_scale, &lo, &hi)));
    }
    thermal_view_->setToolTip(
        f.thermal.empty() ? tr("no thermal camera (a colour-only rig)")
                          : tr("thermal, %1 to %2 °C").arg(lo, 0, 'f', 1).arg(hi, 0, 'f', 1));
    double dlo = 0, dhi = 0;
    depth_view_->SetImage(ToQImage(sensors::ColouriseDepth(f.depth_mm, &dlo, &dhi)));
    depth_view_->setToolTip(tr("depth, %1 to %2 mm").arg(dlo, 0, 'f', 0).arg(dhi, 0, 'f', 0));
    thermal_view_->SetViewport(canvas_->zoom(), canvas_->centreFraction());
    depth_view_->SetViewport(canvas_->zoom(), canvas_->centreFraction());
    chart_->SetCursor(f.time_s);
    if (anchors_.count(index)) {
      anchor_ml_->setValue(anchors_.at(index));
    } else if (f.scale_ml) {
      anchor_ml_->setValue(*f.scale_ml);
    }
  } catch (const std::exception& e) {
    status_->setText(QString::fromStdString(e.what()));
    return;
  }
  UpdateStatus();
}

void LabelsPanel::Readout(int x, int y) {
  if (rgb_.empty() || x < 0 || y < 0 || x >= rgb_.cols || y >= rgb_.rows) return;
  const cv::Vec3b bgr = rgb_.at<cv::Vec3b>(y, x);
  QString text = tr("(%1, %2)  RGB %3 %4 %5  label %6")
                     .arg(x)
                     .arg(y)
                     .arg(bgr[2])
                     .arg(bgr[1])
                     .arg(bgr[0])
                     .arg(canvas_->label().at<uchar>(y, x) ? tr("liquid") : tr("-"));
  if (!depth_.empty() && depth_.size() == rgb_.size()) {
    const int mm = depth_.at<std::uint16_t>(y, x);
    text += mm > 0 ? tr("  depth %1 mm").arg(mm) : tr("  depth: none");
  }
  readout_->setText(text);
}

void LabelsPanel::CopyPrevious() {
  if (!reader_ || frame_ <= 0) return;
  const cv::Mat previous = WorkingLabel(frame_ - 1);
  if (previous.empty()) return;
  ++strokes_[frame_];
  undo_->push(new StrokeCommand(this, frame_, canvas_->label().clone(), previous.clone(),
                                tr("copy the previous frame's label")));
}

void LabelsPanel::CarryForward() {
  if (!reader_ || frame_ < 0 || range_end_->value() <= frame_) {
    status_->setText(tr("Carry forward: set the range's end after the current frame."));
    return;
  }
  const cv::Mat label = canvas_->label().clone();
  std::map<int, cv::Mat> before, after;
  for (int f = frame_ + 1; f <= range_end_->value(); ++f) {
    before[f] = WorkingLabel(f).clone();
    if (before[f].empty()) before[f] = cv::Mat::zeros(label.size(), CV_8UC1);
    after[f] = label;
    ++strokes_[f];
    what_[f] = tr("carried forward from frame %1").arg(frame_);
  }
  undo_->push(new FramesCommand(this, std::move(before), std::move(after),
                                tr("carry frame %1's label to frames %2-%3")
                                    .arg(frame_)
                                    .arg(frame_ + 1)
                                    .arg(range_end_->value())));
}

bool LabelsPanel::StartRethreshold() {
  if (!reader_ || frame_ < 0) return false;
  const int first = frame_, last = std::max(frame_, range_end_->value());
  const double offset = offset_->value();
  // `panel` is used only by the step applied on the GUI thread.
  return StartJob(
      tr("Re-threshold frames %1-%2 at %3 °C").arg(first).arg(last).arg(offset, 0, 'f', 1),
      [panel = this, in = Take(*reader_, context_, dirty_, first, last), first, last,
       offset](const JobControl& control) mutable -> JobRunner::Apply {
        perception::ThermalLabelOptions options;
        options.offset_c = offset;
        const auto context = in.Context();
        const perception::ThermalLabeller labeller = context->Labeller({}, options);
        const dataset::LabelLayer layer(in.reader.dir());
        std::map<int, cv::Mat> before, after;
        for (int f = first; f <= last; ++f) {
          control.ThrowIfCancelled();
          control.Progress(f - first, last - first + 1);
          cv::Mat mask = labeller.Label(in.reader.ReadFrame(f, dataset::kThermal).thermal).mask;
          before[f] = in.Before(layer, f, mask.size());
          after[f] = std::move(mask);
        }
        control.Progress(last - first + 1, last - first + 1);
        return [panel, context, before = std::move(before), after = std::move(after), first, last,
                offset]() mutable {
          panel->context_ = context;
          panel->ApplyFrames(
              std::move(before), std::move(after),
              tr("thermal threshold re-run with offset %1 °C").arg(offset),
              tr("re-threshold frames %1-%2 at %3 °C").arg(first).arg(last).arg(offset, 0, 'f', 1));
        };
      },
      [this](const QString& error) { status_->setText(tr("Re-threshold: %1").arg(error)); });
}

bool LabelsPanel::Rethreshold() {
  return StartRethreshold() && jobs_->Wait();
}

bool LabelsPanel::StartProposeFromDetector(const QString& model_dir) {
  if (!reader_ || frame_ < 0) return false;
  const QString dir = !model_dir.isEmpty() ? model_dir : detector_->currentData().toString();
  if (dir.isEmpty()) {
    status_->setText(tr("Propose: no colour detector (see resources/models)"));
    return false;
  }
  const int first = frame_, last = std::max(frame_, range_end_->value());
  return StartJob(
      tr("Proposing frames %1-%2 from the colour detector").arg(first).arg(last),
      [panel = this, in = Take(*reader_, context_, dirty_, first, last), dir = dir.toStdString(),
       first, last](const JobControl& control) mutable -> JobRunner::Apply {
        learning::DetectorNet net = learning::DetectorNet::Load(dir);
        const QString name = ToQString(std::filesystem::path(dir).filename().string());
        const auto context = in.Context();
        const cv::Rect roi = eval::SequenceRoi(*context);
        const dataset::LabelLayer layer(in.reader.dir());
        std::map<int, cv::Mat> before, after;
        // The recurrent state starts at the range's first frame, as it does at a sequence's start.
        for (int f = first; f <= last; ++f) {
          control.ThrowIfCancelled();
          control.Progress(f - first, last - first + 1);
          const cv::Mat p =
              learning::DetectInRoi(net, in.reader.ReadFrame(f, dataset::kRgb).rgb, roi);
          cv::Mat mask = p >= 0.5f;
          before[f] = in.Before(layer, f, mask.size());
          after[f] = std::move(mask);
        }
        control.Progress(last - first + 1, last - first + 1);
        return [panel, context, before = std::move(before), after = std::move(after), first, last,
                name]() mutable {
          panel->context_ = context;
          panel->ApplyFrames(std::move(before), std::move(after),
                             tr("proposed by the colour detector %1 (P >= 0.5)").arg(name),
                             tr("propose frames %1-%2 from %3").arg(first).arg(last).arg(name));
        };
      },
      [this](const QString& error) { status_->setText(tr("Propose: %1").arg(error)); });
}

bool LabelsPanel::ProposeFromDetector(const QString& model_dir) {
  return StartProposeFromDetector(model_dir) && jobs_->Wait();
}

void LabelsPanel::SetAnchor() {
  if (!reader_ || frame_ < 0) return;
  auto after = anchors_;
  after[frame_] = anchor_ml_->value();
  undo_->push(new AnchorsCommand(
      this, anchors_, after,
      tr("scale anchor %1 ml at frame %2").arg(anchor_ml_->value(), 0, 'f', 1).arg(frame_)));
}

void LabelsPanel::RemoveAnchor() {
  if (!reader_ || !anchors_.count(frame_)) return;
  auto after = anchors_;
  after.erase(frame_);
  undo_->push(new AnchorsCommand(this, anchors_, after,
                                 tr("remove the scale anchor at frame %1").arg(frame_)));
}

bool LabelsPanel::StartRerunGroundTruth() {
  if (!reader_ || RefuseWhileBusy() || !Save()) return false;
  return StartJob(
      tr("Ground truth: observing every frame, then Viterbi"),
      [panel = this, in = Take(*reader_, context_, {}, 0, -1)](
          const JobControl& control) mutable -> JobRunner::Apply {
        const auto context = in.Context();
        // Its own copy: the ground truth writes the thermal labels first when there are none.
        eval::SequenceContext own = *context;
        eval::GroundTruthOptions options;
        options.progress = [&control](int done, int total) {
          control.ThrowIfCancelled();
          control.Progress(done, total);
        };
        const eval::GroundTruth gt = eval::ComputeGroundTruth(own, options);
        return [panel, context, readings = gt.scale_readings, slope = gt.slope,
                intercept = gt.intercept,
                final_ml = gt.volume_ml.empty() ? 0.0 : gt.volume_ml.back()] {
          panel->context_ = context;
          panel->UpdateChart();
          panel->review_ready_ = false;  // the disagreement with the estimates may have changed
          panel->status_->setText(
              tr("Ground truth re-run with %1 scale reading(s) (%2 yours): slope %3, "
                 "intercept %4 ml; the final volume is %5.")
                  .arg(readings)
                  .arg(panel->anchors_.size())
                  .arg(slope, 0, 'f', 3)
                  .arg(intercept, 0, 'f', 1)
                  .arg(FormatMl(final_ml)));
        };
      },
      [this](const QString& error) { status_->setText(tr("Ground truth: %1").arg(error)); });
}

bool LabelsPanel::RerunGroundTruth() {
  return StartRerunGroundTruth() && jobs_->Wait();
}

bool LabelsPanel::Export(const QString& directory) {
  if (!reader_) return false;
  if (hasUnsavedChanges() && !Save()) return false;
  try {
    const std::filesystem::path out = directory.toStdString();
    std::filesystem::create_directories(out);
    // Whole or not at all: the three outputs are put in place together (StagedOutputs).
    StagedOutputs staged(/*overwrite=*/true);
    const auto coco = dataset::ExportCoco(reader_->dir(), staged.Add(out / "labels_coco.json"));
    dataset::ExportIndexMasks(reader_->dir(), staged.Add(out / "masks"));
    const auto columns = dataset::ExportVolumesCsv(reader_->dir(), staged.Add(out / "volumes.csv"));
    staged.Commit();
    status_->setText(tr("Exported %1 labelled frame(s) (%2 corrected) as COCO and index masks, "
                        "and %3 volume column(s), to %4")
                         .arg(coco.frames)
                         .arg(coco.corrected_frames)
                         .arg(columns.size())
                         .arg(directory));
  } catch (const std::exception& e) {
    status_->setText(tr("Export: %1").arg(ToQString(e.what())));
    return false;
  }
  return true;
}

bool LabelsPanel::Save() {
  if (!layer_) return false;
  try {
    for (const auto& [frame, mask] : dirty_) {
      const int n = strokes_.count(frame) ? strokes_[frame] : 0;
      const auto what = what_.find(frame);
      layer_->Save(frame, mask,
                   what != what_.end()
                       ? what->second.toStdString()
                       : "manual correction (" + std::to_string(n) + " edits in the labels panel)");
    }
    if (anchors_dirty_)
      layer_->SaveScaleAnchors(
          anchors_, std::to_string(anchors_.size()) + " scale anchor(s) set in the labels panel");
  } catch (const std::exception& e) {
    status_->setText(tr("Not saved: %1").arg(QString::fromStdString(e.what())));
    return false;
  }
  dirty_.clear();
  strokes_.clear();
  what_.clear();
  anchors_dirty_ = false;
  undo_->setClean();
  UpdateStatus();
  return true;
}

void LabelsPanel::Autosave() {
  if (!layer_) return;
  for (const auto& [frame, mask] : dirty_) {
    try {
      layer_->Autosave(frame, mask);
    } catch (const std::exception&) {
      // The next save reports it; an autosave never interrupts the person working.
    }
  }
}

bool LabelsPanel::StartReviewScan(int direction) {
  if (!reader_) return false;
  // What does not change with edits, found once: frames without a thermal label, jumps in the
  // label's area, and disagreement between ground truth and an estimate.
  return StartJob(
      tr("Finding the frames to review"),
      [panel = this, in = Take(*reader_, context_, {}, 0, -1), series = *series_,
       direction](const JobControl& control) -> JobRunner::Apply {
        const dataset::LabelLayer layer(in.reader.dir());
        const int frames = in.reader.frame_count();
        std::map<int, QString> found;
        int previous_area = -1;
        for (int f = 0; f < frames; ++f) {
          control.ThrowIfCancelled();
          control.Progress(f, frames);
          cv::Mat original;
          try {
            original = layer.Original(f);
          } catch (const InputError&) {
          }
          if (original.empty()) {
            found[f] = tr("no thermal label");
            previous_area = -1;
            continue;
          }
          const int area = cv::countNonZero(original);
          if (previous_area >= 0) {
            const int jump = std::abs(area - previous_area);
            if (jump > std::max(200, static_cast<int>(0.3 * previous_area)))
              found[f] = tr("label area jumps by %1 px").arg(jump);
          }
          previous_area = area;
        }
        // Where a colour detector's saved detections (decant-cli detect) and the thermal label
        // disagree most: more than half of their union, and at least 150 px.
        for (const std::string& model : dataset::DetectionNames(in.reader.dir())) {
          for (int f = 0; f < frames; ++f) {
            control.ThrowIfCancelled();
            if (found.count(f)) continue;
            cv::Mat p, original;
            try {  // a detection or label that does not read is not a reason to review a frame
              p = dataset::ReadDetection(in.reader.dir(), model, f);
              original = layer.Original(f);
            } catch (const InputError&) {
            }
            if (p.empty() || original.empty() || p.size() != original.size()) continue;
            const cv::Mat detected = p >= 128, thermal = original > 0;
            const int differ = cv::countNonZero(detected != thermal);
            const int either = cv::countNonZero(detected | thermal);
            if (differ >= 150 && differ > either / 2)
              found[f] = tr("%1 and the thermal label disagree on %2 px")
                             .arg(ToQString(model))
                             .arg(differ);
          }
        }
        if (!series.groundtruth_ml.empty()) {
          for (const auto& [method, values] : series.estimates_ml) {
            for (std::size_t f = 0; f < std::min(values.size(), series.groundtruth_ml.size());
                 ++f) {
              const double d = values[f] - series.groundtruth_ml[f];
              if (std::isfinite(d) && std::abs(d) > kDisagreeMl && !found.count(int(f)))
                found[int(f)] = tr("ground truth and %1 differ by %2")
                                    .arg(ToQString(method), FormatMl(std::abs(d), 0));
            }
          }
        }
        control.Progress(frames, frames);
        return [panel, found = std::move(found), direction] {
          panel->review_static_ = found;
          panel->review_ready_ = true;
          if (direction != 0) panel->JumpToReview(direction);
        };
      },
      [this](const QString& error) { status_->setText(tr("Review: %1").arg(error)); });
}

std::map<int, QString> LabelsPanel::ReviewFrames() {
  if (!reader_) return {};
  if (!review_ready_ && jobs_->running()) jobs_->Wait();
  if (!review_ready_ && StartReviewScan(0)) jobs_->Wait();
  return CurrentReview();
}

std::map<int, QString> LabelsPanel::CurrentReview() const {
  std::map<int, QString> review = review_static_;
  if (!layer_) return review;
  for (int f : layer_->EditedFrames())
    review[f] = tr("corrected");
  for (const auto& [f, mask] : dirty_)
    review[f] = tr("edited, unsaved");
  return review;
}

void LabelsPanel::JumpToReview(int direction) {
  if (reader_ && !review_ready_) {
    StartReviewScan(direction);  // jumps when it has found them
    return;
  }
  const auto review = CurrentReview();
  int target = -1;
  if (direction > 0) {
    const auto it = review.upper_bound(frame_);
    if (it != review.end()) target = it->first;
  } else {
    auto it = review.lower_bound(frame_);
    if (it != review.begin()) target = std::prev(it)->first;
  }
  if (target < 0) {
    status_->setText(direction > 0 ? tr("No frame to review after this one.")
                                   : tr("No frame to review before this one."));
    return;
  }
  ShowFrame(target);
  status_->setText(status_->text() + tr(" · review: %1").arg(review.at(target)));
}

void LabelsPanel::NextReview() {
  JumpToReview(+1);
}
void LabelsPanel::PreviousReview() {
  JumpToReview(-1);
}

void LabelsPanel::TogglePlay() {
  if (timer_->isActive()) {
    timer_->stop();
    play_->setText(tr("Play"));
  } else if (reader_) {
    const double rate = reader_->meta().frame_rate_hz * speed_->currentData().toDouble();
    timer_->start(std::max(1, static_cast<int>(1000.0 / rate)));
    play_->setText(tr("Pause"));
  }
}

void LabelsPanel::StepForward() {
  if (!reader_) return;
  if (frame_ + 1 >= reader_->frame_count()) {
    if (timer_->isActive()) TogglePlay();
    return;
  }
  ShowFrame(frame_ + 1);
}

void LabelsPanel::StepBack() {
  if (reader_ && frame_ > 0) ShowFrame(frame_ - 1);
}

void LabelsPanel::UpdateStatus() {
  if (!reader_) return;
  status_->setText(tr("frame %1 of %2 · %3 · %4 unsaved frame(s) · %5 corrected frame(s) saved · "
                      "%6 scale anchor(s)%7")
                       .arg(frame_ + 1)
                       .arg(reader_->frame_count())
                       .arg(dirty_.count(frame_)       ? tr("edited, unsaved")
                            : layer_->IsEdited(frame_) ? tr("corrected")
                                                       : tr("thermal label"))
                       .arg(dirty_.size())
                       .arg(layer_->EditedFrames().size())
                       .arg(anchors_.size())
                       .arg(anchors_dirty_ ? tr(" (unsaved)") : QString()));
}

}  // namespace decant::ui
