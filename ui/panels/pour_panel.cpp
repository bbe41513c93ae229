#include "ui/panels/pour_panel.h"

#include <QAreaSeries>
#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QComboBox>
#include <QDateTime>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QLineSeries>
#include <QPushButton>
#include <QSlider>
#include <QSpinBox>
#include <QStandardItemModel>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "decant/sensors/regions.h"
#include "decant/sensors/thermal_image.h"
#include "ui/conversions.h"
#include "ui/models/detector_models.h"
#include "ui/widgets/colour_bar.h"
#include "ui/widgets/image_view.h"
#include "ui/workers/pour_worker.h"

namespace decant::ui {
namespace {

constexpr double kDeg = M_PI / 180.0;
// The estimator chooser's role holding the directory of the detector a volume network was
// trained on.
constexpr int kTrainedDetectorRole = Qt::UserRole + 1;

// RGB blended with the registered thermal image (inferno), the detections in cyan and the
// located container's inside outlined.
cv::Mat Overlay(const engine::Snapshot& s, double blend, double* lo_c, double* hi_c) {
  const cv::Mat& rgb = s.rgb;
  const cv::Mat& labels = s.labels;
  const cv::Mat& regions = s.regions;
  cv::Mat out = rgb.clone();
  if (blend > 0.0 && !s.thermal.empty() && cv::norm(cv::Mat(s.thermal_to_rgb)) > 0.0) {
    const cv::Mat colour = sensors::ColouriseThermal(s.thermal, s.thermal_scale, lo_c, hi_c);
    cv::Mat warped, valid;
    cv::warpPerspective(colour, warped, cv::Mat(s.thermal_to_rgb), rgb.size());
    cv::warpPerspective(cv::Mat(colour.size(), CV_8UC1, cv::Scalar(255)), valid,
                        cv::Mat(s.thermal_to_rgb), rgb.size(), cv::INTER_NEAREST);
    cv::Mat blended;
    cv::addWeighted(rgb, 1.0 - blend, warped, blend, 0.0, blended);
    blended.copyTo(out, valid);
  }
  if (!labels.empty() && labels.size() == rgb.size()) {
    cv::Mat mask;
    if (labels.type() == CV_8UC1) {
      mask = labels > 0;
    } else {
      mask = labels > 0.5;
    }
    cv::Mat tint(rgb.size(), CV_8UC3, cv::Scalar(255, 220, 0));
    cv::Mat blended;
    cv::addWeighted(rgb, 0.45, tint, 0.55, 0.0, blended);
    blended.copyTo(out, mask);
  }
  if (!regions.empty() && regions.size() == rgb.size()) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(regions == sensors::kRegionInner, contours, cv::RETR_EXTERNAL,
                     cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(out, contours, -1, cv::Scalar(0, 200, 255), 1, cv::LINE_AA);
  }
  return out;
}

cv::Mat Heatmap(const cv::Mat& labels, cv::Size size) {
  cv::Mat grey;
  if (labels.empty()) {
    grey = cv::Mat::zeros(size, CV_8UC1);
  } else if (labels.type() == CV_8UC1) {
    grey = labels;
  } else {
    labels.convertTo(grey, CV_8UC1, 255.0);
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_INFERNO);
  return colour;
}

QChartView* MakeChart(QChart* chart, QWidget* parent) {
  chart->legend()->setAlignment(Qt::AlignBottom);
  chart->setMargins(QMargins(4, 4, 4, 4));
  auto* view = new QChartView(chart, parent);
  view->setRenderHint(QPainter::Antialiasing);
  view->setMinimumSize(320, 200);
  return view;
}

}  // namespace

PourPanel::PourPanel(Backends backends, QWidget* parent)
    : QWidget(parent),
      worker_(new PourWorker(std::move(backends), this)),
      container_(new QComboBox(this)),
      initial_(new QDoubleSpinBox(this)),
      target_(new QSlider(Qt::Horizontal, this)),
      target_label_(new QLabel(this)),
      seed_(new QSpinBox(this)),
      controller_(new QComboBox(this)),
      between_steps_(new QCheckBox(tr("read between the bin steps"), this)),
      detector_(new QComboBox(this)),
      estimator_(new QComboBox(this)),
      thermal_camera_(new QCheckBox(tr("thermal camera"), this)),
      start_(new QPushButton(tr("Pour"), this)),
      stop_(new QPushButton(tr("Stop"), this)),
      estop_(new QPushButton(tr("Emergency stop"), this)),
      rgb_(new ImageView(this)),
      heatmap_(new ImageView(this)),
      heatmap_bar_(new ColourBar(cv::COLORMAP_INFERNO, tr("P(liquid)"), this)),
      thermal_bar_(new ColourBar(cv::COLORMAP_INFERNO, tr("thermal"), this)),
      presets_(new QComboBox(this)),
      backend_(new QComboBox(this)),
      readiness_(new QLabel(this)),
      readout_(new QLabel(this)),
      calibration_label_(new QLabel(this)),
      truth_line_(new QLineSeries),
      status_(new QLabel(this)),
      blend_(new QSlider(Qt::Horizontal, this)),
      thermal_range_(new QLabel(this)) {
  blend_->setRange(0, 100);
  blend_->setValue(0);
  blend_->setToolTip(tr("Blend the registered thermal image over RGB"));
  initial_->setRange(50.0, 1000.0);
  initial_->setValue(350.0);
  initial_->setSuffix(tr(" ml"));
  target_->setRange(10, 400);
  target_->setValue(150);
  seed_->setRange(0, 1000000);
  controller_->addItem(tr("paper (PD, stops at the target)"), QStringLiteral("paper"));
  controller_->addItem(tr("predictive (accounts for what is in flight)"),
                       QStringLiteral("predictive"));
  // The detector: the thermal threshold, or each shipped colour network (resources/models).
  detector_->addItem(tr("thermal threshold"), QStringList{QStringLiteral("thermal"), QString()});
  for (const DetectorModel& m : ShippedDetectors())
    detector_->addItem(m.label, QStringList{m.arch, m.dir});
  detector_->setToolTip(
      tr("What finds the liquid: the thermal camera, or a network on the colour image alone. "
         "The heatmap shows its P(liquid)."));
  // The estimator: the model-based HMM, or each model-free volume network.
  estimator_->addItem(tr("model-based (the container's model)"), QString());
  for (const VolumeModel& m : ShippedVolumeModels()) {
    estimator_->addItem(m.label, m.dir);
    estimator_->setItemData(estimator_->count() - 1, m.detector, kTrainedDetectorRole);
  }
  estimator_->setToolTip(
      tr("How the volume is read from the detections: the model-based HMM needs the target "
         "container's 3D model; a model-free network needs neither that nor a thermal camera, "
         "only a colour detector. In the simulator a model-free pour also carries the estimate "
         "up by what the wrist's angle pours from the simulated cup (its outflow prior, from the "
         "volume in the source)."));
  between_steps_->setToolTip(
      tr("The controller reads the volume as the bin edge the estimate last crossed plus the "
         "flow since, rather than the bin-stepped estimate: with 20 bins of 20 ml, a target "
         "half way through a bin is otherwise reached about 10 ml early."));
  thermal_camera_->setChecked(true);
  thermal_camera_->setToolTip(
      tr("The simulated rig has a thermal camera. Unchecked, a colour-only rig: no thermal "
         "image is rendered or recorded, and only a colour detector can pour."));
  estop_->setStyleSheet(QStringLiteral("QPushButton { background: #c62828; color: white; }"));
  estop_->setShortcut(QKeySequence(Qt::Key_Escape));
  estop_->setToolTip(
      tr("Halts the arm where it is (Esc). A software stop, not a safety-rated "
         "one: keep the robot's own e-stop within reach."));
  stop_->setEnabled(false);
  start_->setEnabled(false);
  rgb_->setMinimumSize(320, 240);
  heatmap_->setMinimumSize(320, 240);
  rgb_->SetPlaceholder(tr("Choose a container and press Pour."));
  heatmap_->SetPlaceholder(tr("The detections, as P(liquid) per pixel, show here."));
  heatmap_bar_->SetRange(0.0, 1.0);
  thermal_bar_->setVisible(false);
  status_->setWordWrap(true);
  readiness_->setWordWrap(true);
  readiness_->setTextFormat(Qt::RichText);
  readout_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  readout_->setWordWrap(true);
  calibration_label_->setWordWrap(true);
  // Presets for the target, as a fraction of the chosen container or in millilitres.
  presets_->addItem(tr("Presets..."), QVariant());
  for (const auto& [text, fraction] : std::vector<std::pair<QString, double>>{
           {tr("a quarter full"), 0.25}, {tr("half full"), 0.5}, {tr("three quarters"), 0.75}})
    presets_->addItem(text, fraction);
  for (int ml : {100, 150, 200, 250})
    presets_->addItem(tr("%1 ml").arg(ml), -double(ml));  // negative: millilitres
  backend_->addItem(tr("Simulator (in process)"), QStringLiteral("sim"));
  backend_->addItem(tr("Baxter over ROS1"), QStringLiteral("ros"));
  backend_->setItemData(1,
                        tr("Baxter's right wrist and the rig's cameras on their ROS topics (a "
                           "real robot, or decant-sim-node); ROS_MASTER_URI says where"),
                        Qt::ToolTipRole);
  if (!worker_->hasRos()) {
    if (auto* model = qobject_cast<QStandardItemModel*>(backend_->model()))
      model->item(1)->setEnabled(false);
    backend_->setItemData(1,
                          tr("This build has no ROS: install it with "
                             "packaging/install-deps.sh and rebuild"),
                          Qt::ToolTipRole);
  }
  rig_file_ = new QLineEdit(this);
  rig_file_->setPlaceholderText(tr("rig: the /decant/rig parameter, or a meta.json"));
  rig_file_->setVisible(false);

  auto* form = new QFormLayout;
  form->addRow(tr("Backend"), backend_);
  form->addRow(QString(), rig_file_);
  form->addRow(tr("Target container"), container_);
  form->addRow(tr("In the source"), initial_);
  auto* target_row = new QHBoxLayout;
  target_row->addWidget(target_, 1);
  target_row->addWidget(target_label_);
  form->addRow(tr("Pour"), target_row);
  form->addRow(QString(), presets_);
  form->addRow(tr("Scene seed"), seed_);
  form->addRow(tr("Controller"), controller_);
  form->addRow(QString(), between_steps_);
  form->addRow(tr("Detector"), detector_);
  form->addRow(tr("Estimator"), estimator_);
  form->addRow(tr("Rig"), thermal_camera_);
  form->addRow(tr("Thermal blend"), blend_);
  form->addRow(QString(), thermal_range_);
  auto* calibration_row = new QHBoxLayout;
  auto* load_calibration = new QPushButton(tr("Load..."), this);
  auto* clear_calibration = new QPushButton(tr("Cameras"), this);
  clear_calibration->setToolTip(tr("Use the simulated cameras' own geometry"));
  calibration_row->addWidget(calibration_label_, 1);
  calibration_row->addWidget(load_calibration);
  calibration_row->addWidget(clear_calibration);
  form->addRow(tr("Calibration"), calibration_row);
  auto* note = new QLabel(tr("Esc: emergency stop (software, not safety-rated)"), this);
  note->setStyleSheet(QStringLiteral("color: #777;"));
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(start_);
  buttons->addWidget(stop_);
  buttons->addWidget(estop_);
  auto* controls = new QVBoxLayout;
  controls->addLayout(form);
  controls->addWidget(readiness_);
  controls->addLayout(buttons);
  controls->addWidget(note);
  controls->addWidget(status_);
  controls->addWidget(readout_);
  controls->addStretch(1);

  // The posterior over the volume bins.
  // The posterior as a histogram over volume, in ml: one step per bin, with the target and the
  // median marked.
  posterior_ = new QLineSeries;
  auto* area = new QAreaSeries(posterior_);
  area->setName(tr("P(volume)"));
  area->setColor(QColor(33, 150, 243, 170));
  area->setBorderColor(QColor(21, 101, 192));
  target_mark_ = new QLineSeries;
  target_mark_->setName(tr("target"));
  target_mark_->setColor(QColor(46, 125, 50));
  median_mark_ = new QLineSeries;
  median_mark_->setName(tr("median"));
  median_mark_->setColor(QColor(230, 81, 0));
  auto* posterior_chart = new QChart;
  posterior_chart->addSeries(area);
  posterior_chart->addSeries(target_mark_);
  posterior_chart->addSeries(median_mark_);
  // The spread: a bar at half height from median - spread to median + spread.
  spread_mark_ = new QLineSeries;
  spread_mark_->setName(tr("± spread"));
  spread_mark_->setPen(QPen(QColor(230, 81, 0), 2.0, Qt::DashLine));
  posterior_chart->addSeries(spread_mark_);
  posterior_chart->setTitle(tr("Posterior over volume"));
  bins_axis_ = new QValueAxis;
  bins_axis_->setTitleText(tr("ml in the target"));
  bins_axis_->setRange(0.0, 400.0);
  bins_axis_->setLabelFormat(QStringLiteral("%.0f"));
  posterior_axis_ = new QValueAxis;
  posterior_axis_->setRange(0.0, 1.0);
  posterior_chart->addAxis(bins_axis_, Qt::AlignBottom);
  posterior_chart->addAxis(posterior_axis_, Qt::AlignLeft);
  for (QAbstractSeries* series :
       std::initializer_list<QAbstractSeries*>{area, target_mark_, median_mark_, spread_mark_}) {
    series->attachAxis(bins_axis_);
    series->attachAxis(posterior_axis_);
  }
  // Estimate and target over time.
  estimate_line_ = new QLineSeries;
  estimate_line_->setName(tr("estimate"));
  target_line_ = new QLineSeries;
  target_line_->setName(tr("target"));
  tilt_line_ = new QLineSeries;
  tilt_line_->setName(tr("wrist tilt (°)"));
  auto* volume_chart = new QChart;
  volume_chart->addSeries(estimate_line_);
  volume_chart->addSeries(target_line_);
  volume_chart->addSeries(tilt_line_);
  truth_line_->setName(tr("truth (simulated)"));
  truth_line_->setColor(QColor(0, 150, 0));
  volume_chart->addSeries(truth_line_);
  volume_chart->setTitle(tr("Volume in the target"));
  time_axis_ = new QValueAxis;
  time_axis_->setTitleText(tr("time (s)"));
  time_axis_->setRange(0.0, 25.0);
  volume_axis_ = new QValueAxis;
  volume_axis_->setTitleText(tr("ml"));
  volume_axis_->setRange(0.0, 400.0);
  volume_chart->addAxis(time_axis_, Qt::AlignBottom);
  volume_chart->addAxis(volume_axis_, Qt::AlignLeft);
  for (auto* s : {estimate_line_, target_line_, truth_line_}) {
    s->attachAxis(time_axis_);
    s->attachAxis(volume_axis_);
  }
  tilt_axis_ = new QValueAxis;
  tilt_axis_->setTitleText(tr("tilt (°)"));
  tilt_axis_->setRange(0.0, 135.0);
  volume_chart->addAxis(tilt_axis_, Qt::AlignRight);
  tilt_line_->attachAxis(time_axis_);
  tilt_line_->attachAxis(tilt_axis_);

  auto* grid = new QGridLayout(this);
  grid->addLayout(controls, 0, 0, 2, 1);
  auto* rgb_box = new QHBoxLayout;
  rgb_box->addWidget(rgb_, 1);
  rgb_box->addWidget(thermal_bar_);
  auto* heat_box = new QHBoxLayout;
  heat_box->addWidget(heatmap_, 1);
  heat_box->addWidget(heatmap_bar_);
  grid->addLayout(rgb_box, 0, 1);
  grid->addLayout(heat_box, 0, 2);
  grid->addWidget(MakeChart(posterior_chart, this), 1, 1);
  grid->addWidget(MakeChart(volume_chart, this), 1, 2);
  grid->setColumnStretch(1, 1);
  grid->setColumnStretch(2, 1);

  connect(target_, &QSlider::valueChanged, this, [this](int v) {
    UpdateTargetLabel();
    if (worker_->running()) worker_->SetTarget(v);
  });
  UpdateTargetLabel();
  connect(container_, &QComboBox::currentIndexChanged, this, [this] {
    UpdateTargetRange();
    Prepare();
  });
  connect(initial_, &QDoubleSpinBox::valueChanged, this, [this] { Prepare(); });
  // What the estimator needs is said at once, and the Pour button follows it.
  // A volume network reads the detections it was trained on: choosing one chooses its detector
  // (another may still be chosen after it).
  connect(estimator_, &QComboBox::currentIndexChanged, this, [this](int i) {
    const QString trained = estimator_->itemData(i, kTrainedDetectorRole).toString();
    if (!trained.isEmpty()) {
      const QString want = QFileInfo(trained).canonicalFilePath();
      for (int d = 1; d < detector_->count(); ++d)
        if (QFileInfo(detector_->itemData(d).toStringList().value(1)).canonicalFilePath() == want) {
          detector_->setCurrentIndex(d);
          break;
        }
    }
    UpdateReadiness();
  });
  connect(detector_, &QComboBox::currentIndexChanged, this, [this] { UpdateReadiness(); });
  connect(backend_, &QComboBox::currentIndexChanged, this, [this] {
    const bool ros = backend_->currentData().toString() == QLatin1String("ros");
    rig_file_->setVisible(ros);
    thermal_camera_->setEnabled(!ros);  // a ROS rig says itself whether it has one
    Prepare();
  });
  connect(thermal_camera_, &QCheckBox::toggled, this, [this] { Prepare(); });
  connect(rig_file_, &QLineEdit::editingFinished, this, [this] { Prepare(); });
  connect(seed_, &QSpinBox::valueChanged, this, [this] { Prepare(); });
  connect(presets_, &QComboBox::activated, this, [this](int index) {
    const QVariant v = presets_->itemData(index);
    presets_->setCurrentIndex(0);
    const int i = container_->currentIndex();
    if (!v.isValid() || i < 0 || i >= static_cast<int>(containers_.size())) return;
    const double x = v.toDouble();
    SetTargetMl(x < 0.0 ? -x : x * containers_[i].cavity().capacity_ml());
  });
  connect(load_calibration, &QPushButton::clicked, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, tr("A thermal-to-RGB calibration"),
                                                      QString(), tr("YAML (*.yaml *.yml)"));
    if (!file.isEmpty()) SetCalibration(file);
  });
  connect(clear_calibration, &QPushButton::clicked, this, [this] { SetCalibration(QString()); });
  connect(worker_, &PourWorker::prepared, this, &PourPanel::UpdateReadiness);
  connect(rgb_, &ImageView::hovered, this, &PourPanel::Readout);
  connect(heatmap_, &ImageView::hovered, this, &PourPanel::Readout);
  connect(rgb_, &ImageView::viewportChanged, heatmap_, &ImageView::SetViewport);
  connect(heatmap_, &ImageView::viewportChanged, rgb_, &ImageView::SetViewport);
  SetCalibration(QString());
  connect(start_, &QPushButton::clicked, this, [this] { StartPour(); });
  connect(stop_, &QPushButton::clicked, this, &PourPanel::Stop);
  connect(estop_, &QPushButton::clicked, this, &PourPanel::EmergencyStop);
  connect(worker_, &PourWorker::updated, this, &PourPanel::Refresh);
  connect(worker_, &PourWorker::finished, this, [this](const QString& reason) {
    Refresh();
    last_reason_ = reason;
    stop_->setEnabled(false);
    Q_EMIT pourFinished(reason);
    Prepare();  // a fresh scene for the next pour
  });
}

PourPanel::~PourPanel() = default;

void PourPanel::SetContainers(std::vector<geometry::Container> containers) {
  containers_.clear();
  container_->clear();
  for (auto& c : containers) {
    if (c.definition().id == geometry::kSourceCupId) continue;  // the source, not a target
    container_->addItem(ToQString(c.definition().name), ToQString(c.definition().id));
    containers_.push_back(std::move(c));
  }
  UpdateTargetRange();
}

bool PourPanel::SelectContainer(const QString& id) {
  const int i = container_->findData(id);
  if (i < 0) return false;
  container_->setCurrentIndex(i);
  return true;
}

void PourPanel::SetTargetMl(double ml) {
  target_->setValue(static_cast<int>(std::lround(ml)));
}
void PourPanel::SetInitialMl(double ml) {
  initial_->setValue(ml);
}
bool PourPanel::pouring() const {
  return worker_->running();
}

void PourPanel::UpdateTargetRange() {
  const int i = container_->currentIndex();
  if (i < 0 || i >= static_cast<int>(containers_.size())) return;
  const double capacity = containers_[i].cavity().capacity_ml();
  target_->setMaximum(static_cast<int>(std::min(capacity, 400.0)));
  UpdateTargetLabel();
}

void PourPanel::UpdateTargetLabel() {
  const int i = container_->currentIndex();
  QString text = FormatMl(target_->value(), 0);
  if (i >= 0 && i < static_cast<int>(containers_.size())) {
    const double fraction = target_->value() / containers_[i].cavity().capacity_ml();
    text += tr(" (%1 % full)").arg(std::lround(100.0 * fraction));
  }
  target_label_->setText(text);
}

std::optional<double> PourPanel::wristVelocity() const {
  return worker_->wristVelocity();
}

PourSettings PourPanel::Request() const {
  const int i = container_->currentIndex();
  PourSettings r{containers_[i],
                 initial_->value(),
                 static_cast<double>(target_->value()),
                 static_cast<std::uint64_t>(seed_->value()),
                 controller_->currentData().toString(),
                 QStringLiteral("pours/gui_") +
                     QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd_hhmmss")),
                 calibration_,
                 backend_->currentData().toString(),
                 rig_file_->text().trimmed(),
                 QStringLiteral("thermal"),
                 QString()};
  const QStringList detector = detector_->currentData().toStringList();
  if (detector.size() == 2) {
    r.detector = detector[0];
    r.detector_model = detector[1];
  }
  r.volume_model = estimator_->currentData().toString();
  r.thermal_camera = thermal_camera_->isChecked();
  r.interpolate_steps = between_steps_->isChecked();
  return r;
}

void PourPanel::SetCalibration(const QString& yaml) {
  calibration_ = yaml;
  calibration_label_->setText(yaml.isEmpty() ? tr("the simulated cameras' geometry")
                                             : QFileInfo(yaml).fileName());
  calibration_label_->setToolTip(yaml);
  Prepare();
}

void PourPanel::Prepare() {
  const int i = container_->currentIndex();
  if (i < 0 || i >= static_cast<int>(containers_.size()) || worker_->running()) return;
  worker_->Prepare(Request());
  UpdateReadiness();
}

bool PourPanel::WaitUntilPrepared() {
  const int i = container_->currentIndex();
  if (i < 0 || i >= static_cast<int>(containers_.size())) return false;
  worker_->PrepareNow(Request());
  UpdateReadiness();
  return ready();
}

bool PourPanel::ready() const {
  return worker_->readiness().ready() && !worker_->preparing() && EstimatorNeeds().isEmpty();
}

QString PourPanel::missing() const {
  if (worker_->preparing()) return tr("preparing the rig");
  const QString needs = EstimatorNeeds();
  if (!needs.isEmpty()) return needs;
  return worker_->readiness().missing();
}

QString PourPanel::EstimatorNeeds() const {
  const bool model_free = !estimator_->currentData().toString().isEmpty();
  const bool thermal =
      detector_->currentData().toStringList().value(0) == QStringLiteral("thermal");
  if (model_free && thermal)
    return tr(
        "a model-free estimator reads a colour detector's detections: choose a colour "
        "network as the detector");
  const bool sim = backend_->currentData().toString() == QLatin1String("sim");
  if (thermal && sim && !thermal_camera_->isChecked())
    return tr(
        "the rig has no thermal camera, which the thermal detector reads: choose a colour "
        "network as the detector");
  return {};
}

void PourPanel::UpdateReadiness() {
  const Readiness& r = worker_->readiness();
  auto line = [](bool ok, const QString& what, const QString& text) {
    return QStringLiteral("<span style='color:%1'>%2</span> %3: %4")
        .arg(ok ? QStringLiteral("#2e7d32") : QStringLiteral("#c62828"),
             ok ? QStringLiteral("&#10003;") : QStringLiteral("&#10007;"), what,
             text.toHtmlEscaped());
  };
  readiness_->setText(line(r.robot, tr("Robot"), r.robot_text) + QStringLiteral("<br>") +
                      line(r.located, tr("Container"), r.located_text) + QStringLiteral("<br>") +
                      line(r.calibration, tr("Calibration"), r.calibration_text));
  const bool can = ready() && !worker_->running();
  start_->setEnabled(can);
  start_->setToolTip(can ? tr("Pour the target amount in closed loop")
                         : tr("Not yet: %1").arg(missing()));
}

bool PourPanel::StartPour() {
  const int i = container_->currentIndex();
  if (i < 0 || i >= static_cast<int>(containers_.size())) {
    status_->setText(tr("No target container."));
    return false;
  }
  const PourSettings r = Request();
  QString error;
  if (!worker_->Start(r, &error)) {
    status_->setText(tr("Cannot pour: %1").arg(error));
    UpdateReadiness();
    return false;
  }
  estimate_line_->clear();
  target_line_->clear();
  tilt_line_->clear();
  truth_line_->clear();
  frames_shown_ = 0;
  last_frame_ = -1;
  fps_frames_ = 0;
  fps_since_ms_ = QDateTime::currentMSecsSinceEpoch();
  last_reason_.clear();
  start_->setEnabled(false);
  stop_->setEnabled(true);
  status_->setText(tr("Recording to %1").arg(r.sequence));
  return true;
}

int PourPanel::truthPoints() const {
  return static_cast<int>(truth_line_->count());
}

void PourPanel::Readout(int x, int y) {
  const auto s = shown_;
  if (!s || s->rgb.empty() || x >= s->rgb.cols || y >= s->rgb.rows) return;
  const cv::Vec3b bgr = s->rgb.at<cv::Vec3b>(y, x);
  QString text = tr("(%1, %2) RGB %3 %4 %5").arg(x).arg(y).arg(bgr[2]).arg(bgr[1]).arg(bgr[0]);
  if (!s->labels.empty() && s->labels.size() == s->rgb.size()) {
    const double p = s->labels.type() == CV_8UC1 ? s->labels.at<uchar>(y, x) / 255.0
                                                 : double(s->labels.at<float>(y, x));
    text += tr(" · P(liquid) %1").arg(p, 0, 'f', 2);
  }
  if (!s->depth_mm.empty() && s->depth_mm.size() == s->rgb.size()) {
    const int mm = s->depth_mm.at<std::uint16_t>(y, x);
    text += mm > 0 ? tr(" · depth %1 mm").arg(mm) : tr(" · no depth");
  }
  if (!s->thermal.empty() && cv::norm(cv::Mat(s->thermal_to_rgb)) > 0.0) {
    // The RGB pixel's thermal pixel, through the detector's own registration.
    const cv::Vec3d t = s->thermal_to_rgb.inv() * cv::Vec3d(x, y, 1.0);
    const int u = static_cast<int>(std::lround(t[0] / t[2]));
    const int v = static_cast<int>(std::lround(t[1] / t[2]));
    if (u >= 0 && v >= 0 && u < s->thermal.cols && v < s->thermal.rows) {
      text += tr(" · %1 °C (thermal %2, %3: %4 counts)")
                  .arg(s->thermal_scale.ToCelsius(s->thermal.at<std::uint16_t>(v, u)), 0, 'f', 1)
                  .arg(u)
                  .arg(v)
                  .arg(s->thermal.at<std::uint16_t>(v, u));
    }
  }
  readout_->setText(text);
}

void PourPanel::Stop() {
  worker_->Stop();
}
void PourPanel::EmergencyStop() {
  worker_->EmergencyStop();
}

int PourPanel::histogramBins() const {
  return bins_shown_;
}

double PourPanel::histogramMass() const {
  return mass_shown_;
}

void PourPanel::Refresh() {
  const auto s = worker_->latest();
  if (!s) return;
  if (s->frame_index != last_frame_ && !s->rgb.empty()) {
    last_frame_ = s->frame_index;
    ++frames_shown_;
    ++fps_frames_;
    shown_ = s;
    double lo = 0.0, hi = 0.0;
    rgb_->SetImage(ToQImage(Overlay(*s, blend_->value() / 100.0, &lo, &hi)));
    thermal_range_->setText(
        hi > lo ? tr("thermal %1 to %2 °C (inferno)").arg(lo, 0, 'f', 1).arg(hi, 0, 'f', 1)
                : QString());
    thermal_bar_->setVisible(hi > lo);
    thermal_bar_->SetRange(lo, hi, tr(" °C"));
    heatmap_->SetImage(ToQImage(Heatmap(s->labels, s->rgb.size())));
  }
  if (!s->posterior.empty()) {
    QList<QPointF> steps;
    double mass = 0.0;
    for (std::size_t b = 0; b < s->posterior.size(); ++b) {
      const double lo = s->bins.min_ml + b * s->bins.width_ml();
      const double p = s->posterior[b];
      steps << QPointF(lo, p) << QPointF(lo + s->bins.width_ml(), p);
      mass += p;
    }
    posterior_->replace(steps);
    bins_axis_->setRange(s->bins.min_ml, s->bins.max_ml);
    bins_shown_ = static_cast<int>(s->posterior.size());
    mass_shown_ = mass;
    target_mark_->replace({QPointF(s->target_ml, 0.0), QPointF(s->target_ml, 1.0)});
    if (s->estimate.valid) {
      median_mark_->replace(
          {QPointF(s->estimate.median_ml, 0.0), QPointF(s->estimate.median_ml, 1.0)});
      const double m = s->estimate.median_ml, w = s->estimate.spread_ml;
      spread_mark_->replace({QPointF(m - w, 0.45), QPointF(m - w, 0.55), QPointF(m - w, 0.5),
                             QPointF(m + w, 0.5), QPointF(m + w, 0.45), QPointF(m + w, 0.55)});
    }
  }
  const double t = s->pour_time_s;
  const bool fresh =
      estimate_line_->count() == 0 || t > estimate_line_->at(estimate_line_->count() - 1).x();
  if (s->state != engine::EngineState::kIdle && s->estimate.valid && fresh) {
    estimate_line_->append(t, s->estimate.mean_ml);
    target_line_->append(t, s->target_ml);
    tilt_line_->append(t, s->tilt_rad / kDeg);
    if (s->truth) truth_line_->append(t, s->truth->target_ml);
    if (t > time_axis_->max()) time_axis_->setMax(std::ceil(t / 5.0) * 5.0);
  }
  const qint64 now = QDateTime::currentMSecsSinceEpoch();
  if (now - fps_since_ms_ >= 1000) {
    fps_ = fps_frames_ * 1000.0 / double(now - fps_since_ms_);
    fps_frames_ = 0;
    fps_since_ms_ = now;
  }
  QString text = tr("%1 · robot %2 · %3 · %4 · tilt %5° · estimate %6 ± %7 · target %8")
                     .arg(backend_->currentText().section(QLatin1Char(' '), 0, 0),
                          worker_->robotState(), QString::fromLatin1(engine::ToString(s->state)),
                          QString::fromLatin1(control::ToString(s->control.phase)))
                     .arg(s->tilt_rad / kDeg, 0, 'f', 1)
                     .arg(FormatMl(s->estimate.mean_ml, 0), FormatMl(s->estimate.spread_ml, 0),
                          FormatMl(s->target_ml, 0));
  text += QLatin1Char('\n') +
          tr("%1 fps shown · loop %2 ms (detect %3, observe and filter %4, control %5, "
             "record %6)")
              .arg(fps_, 0, 'f', 1)
              .arg(s->stages.total_ms, 0, 'f', 1)
              .arg(s->stages.detect_ms, 0, 'f', 1)
              .arg(s->stages.observe_ms, 0, 'f', 2)
              .arg(s->stages.control_ms, 0, 'f', 3)
              .arg(s->stages.record_ms, 0, 'f', 1);
  if (s->last_outcome) {
    text += QLatin1Char('\n') + tr("Last pour: %1 (%2 s, estimate %3)")
                                    .arg(QString::fromStdString(s->last_outcome->stop_reason))
                                    .arg(s->last_outcome->duration_s, 0, 'f', 1)
                                    .arg(FormatMl(s->last_outcome->final_estimate_ml, 0));
  }
  if (!s->message.empty()) text += QLatin1Char('\n') + QString::fromStdString(s->message);
  status_->setText(text);
}

}  // namespace decant::ui
