#include "ui/panels/sequence_panel.h"

#include <QChart>
#include <QChartView>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineSeries>
#include <QPushButton>
#include <QScatterSeries>
#include <QShortcut>
#include <QSlider>
#include <QTimer>
#include <QVBoxLayout>
#include <QValueAxis>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/sensors/thermal_image.h"
#include "ui/conversions.h"
#include "ui/widgets/volume_chart.h"

namespace decant::ui {

SequencePanel::SequencePanel(QWidget* parent)
    : QWidget(parent),
      rgb_(new QLabel(this)),
      thermal_(new QLabel(this)),
      status_(new QLabel(
          tr("Open a recorded sequence (File > Open sequence, or decant --sequence DIR)."), this)),
      slider_(new QSlider(Qt::Horizontal, this)),
      opacity_(new QSlider(Qt::Horizontal, this)),
      play_(new QPushButton(tr("Play"), this)),
      timer_(new QTimer(this)),
      chart_(new VolumeChart(this)) {
  for (QLabel* view : {rgb_, thermal_}) {
    view->setMinimumSize(320, 240);
    view->setAlignment(Qt::AlignCenter);
    view->setStyleSheet(QStringLiteral("background: #222; color: #ccc;"));
  }
  opacity_->setRange(0, 100);
  opacity_->setValue(50);
  opacity_->setToolTip(tr("Opacity of the liquid labels over RGB"));
  slider_->setEnabled(false);
  auto* back = new QPushButton(tr("< Frame"), this);
  auto* forward = new QPushButton(tr("Frame >"), this);
  auto* controls = new QHBoxLayout;
  controls->addWidget(back);
  controls->addWidget(play_);
  controls->addWidget(forward);
  controls->addWidget(slider_, 1);
  controls->addWidget(new QLabel(tr("Label opacity"), this));
  controls->addWidget(opacity_);
  auto* views = new QHBoxLayout;
  views->addWidget(rgb_, 1);
  views->addWidget(thermal_, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(views, 3);
  layout->addWidget(chart_, 2);
  layout->addLayout(controls);
  layout->addWidget(status_);
  chart_->setMinimumHeight(200);

  connect(slider_, &QSlider::valueChanged, this, &SequencePanel::ShowFrame);
  connect(chart_, &VolumeChart::timeClicked, this, [this](double t) {
    if (reader_) ShowFrame(reader_->FrameAtTime(t));
  });
  connect(opacity_, &QSlider::valueChanged, this, [this] { ShowFrame(currentFrame()); });
  connect(back, &QPushButton::clicked, this, &SequencePanel::StepBack);
  connect(forward, &QPushButton::clicked, this, &SequencePanel::StepForward);
  connect(play_, &QPushButton::clicked, this, &SequencePanel::TogglePlay);
  connect(timer_, &QTimer::timeout, this, &SequencePanel::StepForward);
  // Video-player keys: space plays, the arrows step.
  auto* space = new QShortcut(QKeySequence(Qt::Key_Space), this);
  connect(space, &QShortcut::activated, this, &SequencePanel::TogglePlay);
  auto* right = new QShortcut(QKeySequence(Qt::Key_Right), this);
  connect(right, &QShortcut::activated, this, &SequencePanel::StepForward);
  auto* left = new QShortcut(QKeySequence(Qt::Key_Left), this);
  connect(left, &QShortcut::activated, this, &SequencePanel::StepBack);
}

SequencePanel::~SequencePanel() = default;

int SequencePanel::frameCount() const {
  return reader_ ? reader_->frame_count() : 0;
}
int SequencePanel::currentFrame() const {
  return slider_->value();
}
int SequencePanel::cursorPoints() const {
  return chart_->cursorPoints();
}

bool SequencePanel::Open(const QString& directory) {
  try {
    auto reader = std::make_unique<dataset::SequenceReader>(directory.toStdString());
    if (reader->frame_count() == 0)
      throw InputError("'" + directory.toStdString() + "': no frames");
    series_ = LoadVolumeSeries(directory.toStdString());
    reader_ = std::move(reader);
  } catch (const std::exception& e) {
    status_->setText(tr("Cannot open the sequence: %1").arg(QString::fromStdString(e.what())));
    return false;
  }
  chart_->SetSeries(series_);
  slider_->setEnabled(true);
  play_->setEnabled(true);
  slider_->setRange(0, reader_->frame_count() - 1);
  slider_->setValue(0);
  ShowFrame(0);
  return true;
}

void SequencePanel::ShowFrame(int index) {
  if (!reader_ || index < 0 || index >= reader_->frame_count()) return;
  try {
    const sensors::Frame f = reader_->ReadFrame(index);
    // RGB with the liquid labels (or, without labels, the true mask) over it.
    cv::Mat overlay = f.rgb.clone();
    const auto labels_path = dataset::LabelsDir(reader_->dir()) / dataset::FrameFileName(index);
    cv::Mat mask = f.truth_mask;
    QString mask_source = tr("true mask");
    if (std::filesystem::exists(labels_path)) {
      mask = dataset::ReadLabel(labels_path, overlay.size());
      mask_source = tr("labels");
    }
    if (!mask.empty() && mask.size() == overlay.size()) {
      cv::Mat tinted = overlay.clone();
      tinted.setTo(cv::Scalar(255, 120, 0), mask);
      const double a = opacity_->value() / 100.0;
      cv::addWeighted(tinted, a, overlay, 1.0 - a, 0.0, overlay);
    }
    rgb_->setPixmap(QPixmap::fromImage(ToQImage(overlay))
                        .scaled(rgb_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
    // Thermal: auto-ranged over the valid pixels, in Celsius.
    // A colour-only rig's sequence has no thermal image: the view says so.
    const auto& scale = reader_->meta().thermal_scale;
    double lo = 0, hi = 0;
    const cv::Mat coloured = sensors::ColouriseThermal(f.thermal, scale, &lo, &hi);
    const QString thermal_range =
        coloured.empty() ? tr("no thermal camera")
                         : tr("thermal %1 to %2 °C").arg(lo, 0, 'f', 1).arg(hi, 0, 'f', 1);
    if (coloured.empty()) {
      thermal_->setPixmap({});
      thermal_->setText(thermal_range);
    } else {
      thermal_->setPixmap(
          QPixmap::fromImage(ToQImage(coloured))
              .scaled(thermal_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
    }
    thermal_->setToolTip(thermal_range);
    const double t = f.time_s;
    chart_->SetCursor(t);
    QString text = tr("frame %1 of %2, %3 s; overlay: %4; %5")
                       .arg(index + 1)
                       .arg(reader_->frame_count())
                       .arg(t, 0, 'f', 2)
                       .arg(mask_source)
                       .arg(thermal_range);
    if (f.truth) text += tr("; truth %1").arg(FormatMl(f.truth->target_ml));
    status_->setText(text);
  } catch (const InputError& e) {
    if (!std::filesystem::is_regular_file(reader_->dir() / "meta.json")) {
      // Deleted or moved while open: say so once, and stop asking for its frames.
      timer_->stop();
      play_->setText(tr("Play"));
      play_->setEnabled(false);
      slider_->setEnabled(false);
      status_->setText(tr("The sequence '%1' is gone (deleted or moved while open); open it "
                          "again from where it is now")
                           .arg(QString::fromStdString(reader_->dir().string())));
      return;
    }
    status_->setText(tr("Frame %1: %2").arg(index).arg(QString::fromStdString(e.what())));
  }
  if (slider_->value() != index) slider_->setValue(index);
}

void SequencePanel::StepForward() {
  if (currentFrame() + 1 >= frameCount()) {
    timer_->stop();
    play_->setText(tr("Play"));
    return;
  }
  slider_->setValue(currentFrame() + 1);
}

void SequencePanel::StepBack() {
  slider_->setValue(std::max(0, currentFrame() - 1));
}

void SequencePanel::TogglePlay() {
  if (timer_->isActive()) {
    timer_->stop();
    play_->setText(tr("Play"));
  } else if (reader_) {
    timer_->start(static_cast<int>(1000.0 / reader_->meta().frame_rate_hz));
    play_->setText(tr("Pause"));
  }
}

}  // namespace decant::ui
