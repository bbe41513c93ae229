#include "ui/panels/labels_panel.h"

#include <QAction>
#include <QButtonGroup>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QSpinBox>
#include <QTimer>
#include <QToolButton>
#include <QUndoCommand>
#include <QUndoStack>
#include <QVBoxLayout>

#include "decant/base/error.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "ui/widgets/label_canvas.h"

namespace decant::ui {

// One stroke (or one copy) on one frame: the label before and after.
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

LabelsPanel::LabelsPanel(QWidget* parent)
    : QWidget(parent),
      canvas_(new LabelCanvas(this)),
      slider_(new QSlider(Qt::Horizontal, this)),
      size_(new QSpinBox(this)),
      opacity_(new QSlider(Qt::Horizontal, this)),
      brush_(new QToolButton(this)),
      eraser_(new QToolButton(this)),
      status_(new QLabel(this)),
      undo_(new QUndoStack(this)) {
  brush_->setText(tr("Brush (B)"));
  eraser_->setText(tr("Eraser (E)"));
  for (auto* b : {brush_, eraser_})
    b->setCheckable(true);
  brush_->setChecked(true);
  brush_->setShortcut(Qt::Key_B);
  eraser_->setShortcut(Qt::Key_E);
  auto* tools = new QButtonGroup(this);
  tools->addButton(brush_);
  tools->addButton(eraser_);
  size_->setRange(1, 100);
  size_->setValue(canvas_->brushRadius());
  size_->setPrefix(tr("radius "));
  size_->setSuffix(tr(" px"));
  opacity_->setRange(0, 100);
  opacity_->setValue(50);
  opacity_->setMaximumWidth(160);
  auto* copy = new QPushButton(tr("Copy previous frame"), this);
  auto* save = new QPushButton(tr("Save"), this);
  auto* undo_button = new QPushButton(tr("Undo"), this);
  auto* redo_button = new QPushButton(tr("Redo"), this);
  status_->setWordWrap(true);

  auto* bar = new QHBoxLayout;
  bar->addWidget(brush_);
  bar->addWidget(eraser_);
  bar->addWidget(size_);
  bar->addWidget(new QLabel(tr("Label opacity"), this));
  bar->addWidget(opacity_);
  bar->addWidget(copy);
  bar->addWidget(undo_button);
  bar->addWidget(redo_button);
  bar->addWidget(save);
  bar->addStretch(1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(bar);
  layout->addWidget(canvas_, 1);
  layout->addWidget(slider_);
  layout->addWidget(status_);

  auto* undo_action = undo_->createUndoAction(this);
  undo_action->setShortcut(QKeySequence::Undo);
  auto* redo_action = undo_->createRedoAction(this);
  redo_action->setShortcuts({QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_Z), QKeySequence::Redo});
  auto* save_action = new QAction(tr("Save labels"), this);
  save_action->setShortcut(QKeySequence::Save);
  auto* bigger = new QAction(this);
  bigger->setShortcut(Qt::Key_BracketRight);
  auto* smaller = new QAction(this);
  smaller->setShortcut(Qt::Key_BracketLeft);
  for (auto* a : {undo_action, redo_action, save_action, bigger, smaller}) {
    a->setShortcutContext(Qt::WidgetWithChildrenShortcut);
    addAction(a);
  }
  connect(bigger, &QAction::triggered, this, [this] { size_->setValue(size_->value() + 1); });
  connect(smaller, &QAction::triggered, this, [this] { size_->setValue(size_->value() - 1); });
  connect(save_action, &QAction::triggered, this, &LabelsPanel::Save);
  connect(undo_button, &QPushButton::clicked, undo_, &QUndoStack::undo);
  connect(redo_button, &QPushButton::clicked, undo_, &QUndoStack::redo);
  connect(save, &QPushButton::clicked, this, &LabelsPanel::Save);
  connect(copy, &QPushButton::clicked, this, &LabelsPanel::CopyPrevious);
  connect(brush_, &QToolButton::toggled, this, [this](bool on) {
    if (on) canvas_->SetTool(LabelCanvas::Tool::kBrush);
  });
  connect(eraser_, &QToolButton::toggled, this, [this](bool on) {
    if (on) canvas_->SetTool(LabelCanvas::Tool::kEraser);
  });
  connect(size_, &QSpinBox::valueChanged, canvas_, &LabelCanvas::SetBrushRadius);
  connect(opacity_, &QSlider::valueChanged, this,
          [this](int v) { canvas_->SetOpacity(v / 100.0); });
  connect(slider_, &QSlider::valueChanged, this, &LabelsPanel::ShowFrame);
  connect(canvas_, &LabelCanvas::strokeFinished, this,
          [this](const cv::Mat& before, const cv::Mat& after) {
            const QString what = canvas_->tool() == LabelCanvas::Tool::kBrush ? tr("brush stroke")
                                                                              : tr("eraser stroke");
            ++strokes_[frame_];
            undo_->push(new StrokeCommand(this, frame_, before, after, what));
          });
  connect(canvas_, &LabelCanvas::hovered, this, [this](int, int) {});
  auto* autosave = new QTimer(this);
  autosave->setInterval(20000);
  connect(autosave, &QTimer::timeout, this, &LabelsPanel::Autosave);
  autosave->start();
  status_->setText(tr("Open a sequence (File > Open sequence) to correct its labels."));
}

LabelsPanel::~LabelsPanel() = default;

int LabelsPanel::frameCount() const {
  return reader_ ? reader_->frame_count() : 0;
}

bool LabelsPanel::Open(const QString& directory) {
  try {
    auto reader = std::make_unique<dataset::SequenceReader>(directory.toStdString());
    auto layer = std::make_unique<dataset::LabelLayer>(directory.toStdString());
    reader_ = std::move(reader);
    layer_ = std::move(layer);
  } catch (const std::exception& e) {
    status_->setText(tr("Cannot open %1: %2").arg(directory, QString::fromStdString(e.what())));
    return false;
  }
  dirty_.clear();
  strokes_.clear();
  undo_->clear();
  // Work that was not saved last time, back from the autosave.
  for (int f : layer_->AutosavedFrames())
    dirty_[f] = layer_->Autosaved(f);
  frame_ = -1;
  slider_->setRange(0, std::max(0, reader_->frame_count() - 1));
  slider_->setValue(0);
  ShowFrame(0);
  return true;
}

cv::Mat LabelsPanel::currentLabel() const {
  return canvas_->label().clone();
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

void LabelsPanel::ShowFrame(int index) {
  if (!reader_ || index < 0 || index >= reader_->frame_count()) return;
  frame_ = index;
  if (slider_->value() != index) slider_->setValue(index);
  try {
    const sensors::Frame f = reader_->ReadFrame(index, dataset::kRgb);
    canvas_->SetImage(f.rgb);
    const auto it = dirty_.find(index);
    canvas_->SetLabel(it != dirty_.end() ? it->second : layer_->Effective(index));
  } catch (const std::exception& e) {
    status_->setText(QString::fromStdString(e.what()));
    return;
  }
  UpdateStatus();
}

void LabelsPanel::CopyPrevious() {
  if (!reader_ || frame_ <= 0) return;
  const auto it = dirty_.find(frame_ - 1);
  const cv::Mat previous = it != dirty_.end() ? it->second : layer_->Effective(frame_ - 1);
  if (previous.empty()) return;
  ++strokes_[frame_];
  undo_->push(new StrokeCommand(this, frame_, canvas_->label().clone(), previous.clone(),
                                tr("copy the previous frame's label")));
}

bool LabelsPanel::Save() {
  if (!layer_) return false;
  try {
    for (const auto& [frame, mask] : dirty_) {
      const int n = strokes_.count(frame) ? strokes_[frame] : 0;
      layer_->Save(frame, mask,
                   "manual correction (" + std::to_string(n) + " edits in the labels panel)");
    }
  } catch (const std::exception& e) {
    status_->setText(tr("Not saved: %1").arg(QString::fromStdString(e.what())));
    return false;
  }
  dirty_.clear();
  strokes_.clear();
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

void LabelsPanel::UpdateStatus() {
  if (!reader_) return;
  status_->setText(tr("frame %1 of %2 · %3 · %4 unsaved frame(s) · %5 corrected frame(s) saved")
                       .arg(frame_ + 1)
                       .arg(reader_->frame_count())
                       .arg(dirty_.count(frame_)       ? tr("edited, unsaved")
                            : layer_->IsEdited(frame_) ? tr("corrected")
                                                       : tr("thermal label"))
                       .arg(dirty_.size())
                       .arg(layer_->EditedFrames().size()));
}

}  // namespace decant::ui
