#include "ui/panels/calibration_panel.h"

#include <QBarCategoryAxis>
#include <QBarSet>
#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSlider>
#include <QSplitter>
#include <QStackedBarSeries>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QValueAxis>
#include <filesystem>
#include <optional>
#include <set>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/calibration/coverage.h"
#include "decant/calibration/intrinsics.h"
#include "decant/calibration/thermal_to_rgb.h"
#include "ui/conversions.h"
#include "ui/widgets/image_view.h"

namespace decant::ui {

namespace fs = std::filesystem;

struct CalibrationPanel::State {
  fs::path folder;
  std::string detected_with;  // the board the views were searched for ("8x6")
  // Thermal-to-RGB pairs.
  std::vector<calibration::ImagePair> pairs;
  calibration::ThermalCalibration detected;  // boards found, not fitted
  std::optional<calibration::ThermalCalibration> solved;
  // One camera's views.
  std::vector<calibration::NamedImage> images;
  std::vector<calibration::IntrinsicsView> views;
  std::optional<calibration::IntrinsicsResult> intrinsics;
  std::set<std::string> excluded;

  // The views as last solved (residuals, reasons), else as found.
  const std::vector<calibration::ViewReport>& Views() const {
    return solved ? solved->views : detected.views;
  }

  std::string Name(int i) const { return !pairs.empty() ? pairs[i].name : images[i].name; }
};

namespace {

// 8-bit BGR for display: colour as it is, thermal counts normalised and coloured.
cv::Mat ForDisplay(const cv::Mat& image, bool thermal) {
  cv::Mat out;
  if (thermal) {
    cv::applyColorMap(calibration::NormaliseForDetection(image), out, cv::COLORMAP_INFERNO);
  } else if (image.channels() == 1) {
    cv::cvtColor(calibration::NormaliseForDetection(image), out, cv::COLOR_GRAY2BGR);
  } else {
    out = image.depth() == CV_8U ? image.clone() : calibration::NormaliseForDetection(image);
    if (out.channels() == 1) cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  }
  return out;
}

QImage WithCorners(const cv::Mat& image, bool thermal, const calibration::BoardSpec& board,
                   const std::vector<cv::Point2f>& corners) {
  cv::Mat shown = ForDisplay(image, thermal);
  if (!corners.empty()) cv::drawChessboardCorners(shown, board.pattern(), corners, true);
  return ToQImage(shown);
}

QString Found(bool found, std::size_t corners) {
  return found ? QObject::tr("%1 corners").arg(corners) : QObject::tr("not found");
}

}  // namespace

CalibrationPanel::CalibrationPanel(Backends backends, QWidget* parent)
    : QWidget(parent),
      backends_(std::move(backends)),
      state_(std::make_unique<State>()),
      board_(new QLineEdit(QStringLiteral("8x6"), this)),
      square_(new QDoubleSpinBox(this)),
      model_(new QComboBox(this)),
      fix_aspect_(new QCheckBox(tr("Fix aspect (fx = fy)"), this)),
      solve_(new QPushButton(tr("Solve"), this)),
      save_(new QPushButton(tr("Save YAML..."), this)),
      table_(new QTableWidget(0, kColumns, this)),
      rgb_view_(new ImageView(this)),
      thermal_view_(new ImageView(this)),
      overlay_view_(new ImageView(this)),
      blend_(new QSlider(Qt::Horizontal, this)),
      chart_view_(new QChartView(this)),
      status_(new QLabel(tr("Open a folder of checkerboard views (rgb/ and thermal/ for the "
                            "thermal-to-RGB registration, or one camera's images for its "
                            "intrinsics), or capture views from the simulator."),
                         this)),
      caption_(new QLabel(this)),
      jobs_(new JobRunner(this)),
      job_row_(new QWidget(this)),
      job_text_(new QLabel(this)),
      job_bar_(new QProgressBar(this)),
      job_cancel_(new QPushButton(tr("Cancel"), this)) {
  board_->setMaximumWidth(60);
  board_->setToolTip(tr("Inner corners, columns x rows"));
  square_->setRange(0.001, 1.0);
  square_->setDecimals(3);
  square_->setSingleStep(0.005);
  square_->setValue(0.03);
  square_->setSuffix(tr(" m"));
  model_->addItem(tr("affine (the paper's)"), QStringLiteral("affine"));
  model_->addItem(tr("homography"), QStringLiteral("homography"));
  auto* open = new QPushButton(tr("Open folder..."), this);
  auto* capture = new QPushButton(tr("Capture from simulator"), this);
  auto* load = new QPushButton(tr("Load YAML..."), this);
  solve_->setEnabled(false);
  save_->setEnabled(false);

  auto* bar = new QHBoxLayout;
  bar->addWidget(open);
  bar->addWidget(capture);
  bar->addSpacing(12);
  bar->addWidget(new QLabel(tr("Board"), this));
  bar->addWidget(board_);
  bar->addWidget(new QLabel(tr("Square"), this));
  bar->addWidget(square_);
  bar->addWidget(new QLabel(tr("Model"), this));
  bar->addWidget(model_);
  bar->addWidget(fix_aspect_);
  bar->addSpacing(12);
  bar->addWidget(solve_);
  bar->addWidget(save_);
  bar->addWidget(load);
  bar->addStretch(1);

  table_->setHorizontalHeaderLabels(
      {tr("Use"), tr("View"), tr("RGB"), tr("Thermal"), tr("Residual px"), tr("Why not used")});
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->verticalHeader()->hide();
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);

  auto* coverage = new QGroupBox(tr("Coverage of the views used"), this);
  auto* coverage_form = new QFormLayout(coverage);
  for (int i = 0; i < 4; ++i) {
    coverage_[i] = new QProgressBar(this);
    coverage_[i]->setRange(0, 100);
    coverage_[i]->setValue(0);
    coverage_form->addRow(tr(calibration::Coverage::kNames[i]), coverage_[i]);
  }
  coverage->setToolTip(
      tr("As the ROS calibrator shows them: how far the views spread the board across the image "
         "(X, Y), in size, and in tilt (Skew). Full bars cover what a good calibration needs."));

  for (ImageView* view : {rgb_view_, thermal_view_, overlay_view_})
    view->setMinimumSize(240, 180);
  // The three show the same board: zoom and pan together.
  for (ImageView* from : {rgb_view_, overlay_view_}) {
    for (ImageView* to : {rgb_view_, overlay_view_}) {
      if (from != to) connect(from, &ImageView::viewportChanged, to, &ImageView::SetViewport);
    }
  }
  blend_->setRange(0, 100);
  blend_->setValue(50);
  blend_->setToolTip(tr("Thermal (warped by the fit) over RGB"));
  chart_view_->setMinimumHeight(180);
  chart_view_->setRenderHint(QPainter::Antialiasing);

  auto* left = new QWidget(this);
  auto* left_layout = new QVBoxLayout(left);
  left_layout->setContentsMargins(0, 0, 0, 0);
  left_layout->addWidget(table_, 1);
  left_layout->addWidget(coverage);

  auto* images = new QHBoxLayout;
  images->addWidget(rgb_view_);
  images->addWidget(thermal_view_);
  auto* overlay_box = new QVBoxLayout;
  overlay_box->addWidget(overlay_view_, 1);
  auto* blend_row = new QHBoxLayout;
  blend_row->addWidget(new QLabel(tr("Overlay blend"), this));
  blend_row->addWidget(blend_);
  overlay_box->addLayout(blend_row);
  auto* lower = new QHBoxLayout;
  lower->addWidget(chart_view_, 1);
  lower->addLayout(overlay_box, 1);
  auto* right = new QWidget(this);
  auto* right_layout = new QVBoxLayout(right);
  right_layout->setContentsMargins(0, 0, 0, 0);
  right_layout->addLayout(images, 1);
  caption_->setWordWrap(true);
  right_layout->addWidget(caption_);
  right_layout->addLayout(lower, 1);

  auto* split = new QSplitter(Qt::Horizontal, this);
  split->addWidget(left);
  split->addWidget(right);
  split->setStretchFactor(1, 2);
  split->setSizes({440, 840});

  status_->setWordWrap(true);
  status_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(bar);
  layout->addWidget(split, 1);
  auto* job_layout = new QHBoxLayout(job_row_);
  job_layout->setContentsMargins(0, 0, 0, 0);
  job_layout->addWidget(job_text_);
  job_layout->addWidget(job_bar_, 1);
  job_layout->addWidget(job_cancel_);
  job_cancel_->setToolTip(tr("Stop the job; the panel stays as it was"));
  job_row_->hide();
  layout->addWidget(job_row_);
  layout->addWidget(status_);

  connect(open, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open checkerboard views"));
    if (!dir.isEmpty()) StartOpenFolder(dir);
  });
  connect(capture, &QPushButton::clicked, this, [this] {
    const QString dir =
        QFileDialog::getExistingDirectory(this, tr("Folder for the simulated views"));
    if (!dir.isEmpty()) StartCaptureSimulated(dir, 12, 1);
  });
  connect(solve_, &QPushButton::clicked, this, &CalibrationPanel::StartSolve);
  connect(save_, &QPushButton::clicked, this, [this] {
    const bool thermal = mode_ == Mode::kThermalToRgb;
    const QString file = QFileDialog::getSaveFileName(
        this, thermal ? tr("Save the thermal-to-RGB calibration") : tr("Save camera_info"),
        thermal ? QStringLiteral("thermal_to_rgb.yaml") : QStringLiteral("camera_info.yaml"),
        tr("YAML (*.yaml *.yml)"));
    if (!file.isEmpty()) SaveYaml(file);
  });
  connect(load, &QPushButton::clicked, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, tr("Load a thermal-to-RGB calibration"),
                                                      QString(), tr("YAML (*.yaml *.yml)"));
    if (!file.isEmpty()) LoadYaml(file);
  });
  connect(table_, &QTableWidget::currentCellChanged, this,
          [this](int row, int, int, int) { ShowView(row); });
  connect(table_, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* item) {
    if (filling_ || item->column() != kUse) return;
    SetExcluded(item->row(), item->checkState() != Qt::Checked);
  });
  connect(blend_, &QSlider::valueChanged, this, [this] { UpdateOverlay(); });
  // While a job runs, nothing may change the views, the board or the exclusions it read.
  job_conflicts_ = {open, capture, load, board_, square_, table_, chart_view_};
  connect(job_cancel_, &QPushButton::clicked, jobs_, &JobRunner::Cancel);
  connect(jobs_, &JobRunner::started, this, [this](const QString& title) {
    job_text_->setText(title);
    job_bar_->setRange(0, 0);  // busy until the first report
    UpdateControls();
  });
  connect(jobs_, &JobRunner::progress, this, [this](int done, int total, const QString&) {
    job_bar_->setRange(0, total);
    job_bar_->setValue(done);
  });
  connect(jobs_, &JobRunner::finished, this, [this](bool, bool cancelled, const QString&) {
    UpdateControls();
    if (!cancelled) return;
    UpdateRows();  // an exclusion made for a cancelled solve shows beside the last fit
    status_->setText(tr("%1: cancelled, the panel is as it was.").arg(jobs_->title()));
  });
  UpdateChart();
}

CalibrationPanel::~CalibrationPanel() {
  const QSignalBlocker quiet(jobs_);
  jobs_->Stop();
}

void CalibrationPanel::UpdateControls() {
  const bool busy = jobs_->running();
  job_row_->setVisible(busy);
  for (QWidget* w : job_conflicts_)
    w->setEnabled(!busy);
  solve_->setEnabled(!busy && mode_ != Mode::kNone);
  save_->setEnabled(!busy && solved());
  model_->setEnabled(!busy && mode_ != Mode::kIntrinsics);
  fix_aspect_->setEnabled(!busy && mode_ != Mode::kThermalToRgb);
}

bool CalibrationPanel::RefuseWhileBusy() {
  if (!jobs_->running()) return false;
  status_->setText(tr("%1 is running: wait for it, or cancel it.").arg(jobs_->title()));
  return true;
}

bool CalibrationPanel::Fail(const QString& why) {
  status_->setText(why);
  return false;
}

void CalibrationPanel::Reset() {
  *state_ = State{};
  mode_ = Mode::kNone;
  selected_ = -1;
  rgb_image_ = thermal_image_ = overlay_image_ = QImage();
}

bool CalibrationPanel::OpenFolder(const QString& directory) {
  return StartOpenFolder(directory) && jobs_->Wait();
}

bool CalibrationPanel::StartOpenFolder(const QString& directory) {
  return StartFinding(directory, {});
}

bool CalibrationPanel::StartFinding(const QString& directory, std::function<void()> then) {
  if (RefuseWhileBusy()) return false;
  calibration::BoardSpec board;
  try {
    board = calibration::ParseBoard(board_->text().toStdString(), square_->value());
  } catch (const InputError& e) {
    return Fail(tr("Board: %1").arg(ToQString(e.what())));
  }
  // `panel` is used only by the step applied on the GUI thread.
  return jobs_->Start(
      tr("Finding the checkerboard in each view"),
      [panel = this, dir = fs::path(directory.toStdString()), board,
       board_text = board_->text().toStdString(), directory,
       then = std::move(then)](const JobControl& control) -> JobRunner::Apply {
        auto found = std::make_shared<State>();
        found->folder = dir;
        found->detected_with = board_text;
        const auto report = [&control](int done, int total) {
          control.ThrowIfCancelled();
          control.Progress(done, total);
        };
        Mode mode;
        if (fs::is_directory(dir / "rgb") && fs::is_directory(dir / "thermal")) {
          found->pairs = calibration::LoadImagePairs(dir);
          calibration::ThermalCalibrationOptions o;
          o.board = board;
          found->detected = calibration::DetectBoards(found->pairs, o, report);
          mode = Mode::kThermalToRgb;
        } else {
          found->images = calibration::LoadImages(dir);
          calibration::IntrinsicsOptions o;
          o.board = board;
          found->views = calibration::DetectIntrinsicsViews(found->images, o, report);
          mode = Mode::kIntrinsics;
        }
        return [panel, found, mode, directory, then] {
          panel->Reset();
          *panel->state_ = std::move(*found);
          panel->mode_ = mode;
          panel->Opened(directory);
          if (then) then();
        };
      },
      [this](const QString& error) {
        Reset();
        FillTable();
        UpdateControls();
        Fail(error);
      });
}

void CalibrationPanel::Opened(const QString& directory) {
  UpdateControls();
  FillTable();
  int found = 0;
  for (int i = 0; i < viewCount(); ++i)
    found += usedInFit(i) ? 1 : 0;
  status_->setText(tr("%1: %2 view(s), the board found in %3 (%4). Solve to fit.")
                       .arg(directory)
                       .arg(viewCount())
                       .arg(found)
                       .arg(mode_ == Mode::kThermalToRgb ? tr("both images") : tr("the image")));
  if (viewCount() > 0) SelectView(0);
}

bool CalibrationPanel::CaptureSimulated(const QString& directory, int views, int seed) {
  return StartCaptureSimulated(directory, views, seed) && jobs_->Wait();
}

bool CalibrationPanel::StartCaptureSimulated(const QString& directory, int views, int seed) {
  if (RefuseWhileBusy()) return false;
  try {  // the views are opened with it: a board that does not parse is said before rendering
    calibration::ParseBoard(board_->text().toStdString(), square_->value());
  } catch (const InputError& e) {
    return Fail(tr("Board: %1").arg(ToQString(e.what())));
  }
  if (!backends_.render_calibration_views)
    return Fail(tr("Capture: no simulator was given to this window"));
  CalibrationCapture capture;
  capture.views = views;
  capture.seed = static_cast<std::uint64_t>(seed);
  capture.out = directory.toStdString();
  // Rendered, then opened as a second job (which the first one's result starts).
  return jobs_->Start(
      tr("Rendering %1 simulated views").arg(views),
      [panel = this, render = backends_.render_calibration_views, capture,
       directory](const JobControl&) -> JobRunner::Apply {
        render(capture);
        return [panel, directory] { panel->StartOpenFolder(directory); };
      },
      [this](const QString& error) { Fail(tr("Capture: %1").arg(error)); });
}

int CalibrationPanel::viewCount() const {
  return static_cast<int>(mode_ == Mode::kThermalToRgb ? state_->pairs.size()
                                                       : state_->images.size());
}

bool CalibrationPanel::solved() const {
  return state_->solved.has_value() || state_->intrinsics.has_value();
}

double CalibrationPanel::rmsPx() const {
  if (state_->solved) return state_->solved->rms_px;
  if (state_->intrinsics) return state_->intrinsics->rms_px;
  return -1.0;
}

double CalibrationPanel::residualPx(int view) const {
  if (view < 0 || view >= viewCount()) return -1.0;
  if (state_->solved && view < static_cast<int>(state_->solved->views.size()))
    return state_->solved->views[view].rms_px;
  if (state_->intrinsics) {
    const auto& used = state_->intrinsics->used;
    const auto it = std::find(used.begin(), used.end(), state_->Name(view));
    if (it != used.end()) return state_->intrinsics->per_view_rms_px[it - used.begin()];
  }
  return -1.0;
}

bool CalibrationPanel::usedInFit(int view) const {
  if (view < 0 || view >= viewCount()) return false;
  if (mode_ == Mode::kThermalToRgb) {
    const auto& views = state_->Views();
    return views[view].used;
  }
  if (state_->intrinsics) {
    const auto& used = state_->intrinsics->used;
    return std::find(used.begin(), used.end(), state_->Name(view)) != used.end();
  }
  return state_->views[view].detection.found && !isExcluded(view);
}

bool CalibrationPanel::isExcluded(int view) const {
  return view >= 0 && view < viewCount() && state_->excluded.count(state_->Name(view)) > 0;
}

void CalibrationPanel::SetExcluded(int view, bool excluded) {
  if (view < 0 || view >= viewCount() || isExcluded(view) == excluded || RefuseWhileBusy()) return;
  if (excluded) {
    state_->excluded.insert(state_->Name(view));
  } else {
    state_->excluded.erase(state_->Name(view));
  }
  // Exclude and solve again, as MATLAB's calibrator does; before a first solve only mark it.
  if (solved()) {
    StartSolve();
  } else {
    UpdateRows();
  }
}

bool CalibrationPanel::Solve() {
  return StartSolve() && jobs_->Wait();
}

bool CalibrationPanel::StartSolve() {
  if (mode_ == Mode::kNone) return Fail(tr("Open a folder of views first."));
  if (RefuseWhileBusy()) return false;
  if (board_->text().toStdString() != state_->detected_with) {
    // A different board: the corners found so far are for the old one. Find them again, then
    // solve with the same views excluded.
    return StartFinding(QString::fromStdString(state_->folder.string()),
                        [this, excluded = state_->excluded] {
                          state_->excluded = excluded;
                          StartSolve();
                        });
  }
  const std::vector<std::string> excluded(state_->excluded.begin(), state_->excluded.end());
  const QString model = model_->currentData().toString();
  calibration::ThermalCalibrationOptions thermal;
  calibration::IntrinsicsOptions intrinsics;
  try {
    const auto board = calibration::ParseBoard(board_->text().toStdString(), square_->value());
    thermal.board = intrinsics.board = board;
    thermal.model = calibration::ParseMappingModel(model.toStdString());
    intrinsics.fix_aspect = fix_aspect_->isChecked();
  } catch (const InputError& e) {
    SolveFailed(ToQString(e.what()));
    return false;
  }
  // The fit reads copies of the corners found (not the images); `panel` is used only by the step
  // applied on the GUI thread.
  JobRunner::Job job;
  if (mode_ == Mode::kThermalToRgb) {
    job = [panel = this, detected = state_->detected, excluded, thermal,
           model](const JobControl&) -> JobRunner::Apply {
      auto solved = calibration::Resolve(detected, excluded, thermal);
      return [panel, solved = std::move(solved), model] {
        panel->state_->solved = solved;
        panel->status_->setText(tr("Thermal to RGB (%1): RMS %2 px over %3 view(s); %4 not used.")
                                    .arg(model)
                                    .arg(solved.rms_px, 0, 'f', 2)
                                    .arg(solved.views_used())
                                    .arg(solved.views_rejected()));
        Q_EMIT panel->calibrationChanged(QString());
        panel->Solved();
      };
    };
  } else {
    job = [panel = this, views = state_->views, excluded,
           intrinsics](const JobControl&) -> JobRunner::Apply {
      auto r = calibration::SolveIntrinsics(views, excluded, intrinsics);
      return [panel, r = std::move(r)] {
        panel->state_->intrinsics = r;
        panel->status_->setText(
            tr("Intrinsics: RMS %1 px over %2 view(s); fx %3, fy %4, cx %5, cy %6.")
                .arg(r.rms_px, 0, 'f', 3)
                .arg(r.used.size())
                .arg(r.K(0, 0), 0, 'f', 2)
                .arg(r.K(1, 1), 0, 'f', 2)
                .arg(r.K(0, 2), 0, 'f', 2)
                .arg(r.K(1, 2), 0, 'f', 2));
        panel->Solved();
      };
    };
  }
  return jobs_->Start(tr("Solving"), std::move(job),
                      [this](const QString& error) { SolveFailed(error); });
}

void CalibrationPanel::Solved() {
  UpdateControls();
  UpdateRows();
  ShowView(selected_);
}

void CalibrationPanel::SolveFailed(const QString& why) {
  state_->solved.reset();
  state_->intrinsics.reset();
  UpdateRows();
  UpdateControls();
  Fail(tr("Cannot solve: %1").arg(why));
}

bool CalibrationPanel::SaveYaml(const QString& file) {
  try {
    if (state_->solved) {
      state_->solved->Save(file.toStdString());
      Q_EMIT calibrationChanged(file);
    } else if (state_->intrinsics) {
      const QString name = QFileInfo(QString::fromStdString(state_->folder.string())).fileName();
      calibration::WriteCameraInfoYaml(file.toStdString(), name.toStdString(), *state_->intrinsics);
    } else {
      return Fail(tr("Nothing to save: solve first."));
    }
  } catch (const InputError& e) {
    return Fail(ToQString(e.what()));
  }
  status_->setText(tr("Saved %1").arg(file));
  return true;
}

bool CalibrationPanel::LoadYaml(const QString& file) {
  if (RefuseWhileBusy()) return false;
  try {
    auto loaded = calibration::ThermalCalibration::Load(file.toStdString());
    if (mode_ == Mode::kThermalToRgb) {
      // Keep this folder's detections; the residuals are the loaded mapping's on them.
      calibration::ThermalCalibration shown = state_->detected;
      shown.model = loaded.model;
      shown.thermal_to_rgb = loaded.thermal_to_rgb;
      shown.rms_px = loaded.rms_px;
      shown.RecomputeResiduals();
      state_->solved = std::move(shown);
    } else {
      Reset();
      mode_ = Mode::kNone;
      state_->solved = std::move(loaded);
      FillTable();
    }
  } catch (const InputError& e) {
    return Fail(ToQString(e.what()));
  }
  UpdateControls();
  UpdateRows();
  ShowView(selected_);
  status_->setText(tr("Loaded %1: %2, RMS %3 px when it was solved.")
                       .arg(file, ToQString(calibration::ToString(state_->solved->model)))
                       .arg(state_->solved->rms_px, 0, 'f', 2));
  Q_EMIT calibrationChanged(file);
  return true;
}

void CalibrationPanel::FillTable() {
  filling_ = true;
  table_->setRowCount(viewCount());
  for (int i = 0; i < viewCount(); ++i) {
    for (int c = 0; c < kColumns; ++c)
      table_->setItem(i, c, new QTableWidgetItem);
    table_->item(i, kName)->setText(ToQString(state_->Name(i)));
  }
  table_->setColumnHidden(kThermal, mode_ == Mode::kIntrinsics);
  filling_ = false;
  UpdateRows();
}

void CalibrationPanel::UpdateRows() {
  filling_ = true;
  for (int i = 0; i < viewCount(); ++i) {
    QString rgb, thermal, reason;
    bool usable = false;
    if (mode_ == Mode::kThermalToRgb) {
      const auto& v = state_->Views()[i];
      rgb = Found(v.rgb_found, v.rgb_corners.size());
      thermal = Found(v.thermal_found, v.thermal_detected.size());
      usable = !v.rgb_corners.empty() && !v.thermal_corners.empty();
      reason = ToQString(v.reason);
      if (isExcluded(i)) reason = tr("excluded by the user");
    } else {
      const auto& d = state_->views[i].detection;
      rgb = Found(d.found, d.corners.size());
      usable = d.found;
      reason =
          d.found ? (isExcluded(i) ? tr("excluded by the user") : QString()) : ToQString(d.reason);
    }
    QTableWidgetItem* use = table_->item(i, kUse);
    use->setFlags(usable ? Qt::ItemIsEnabled | Qt::ItemIsUserCheckable | Qt::ItemIsSelectable
                         : Qt::ItemIsSelectable);
    use->setCheckState(usable && !isExcluded(i) ? Qt::Checked : Qt::Unchecked);
    table_->item(i, kRgb)->setText(rgb);
    table_->item(i, kThermal)->setText(thermal);
    const double residual = residualPx(i);
    table_->item(i, kResidual)
        ->setText(residual >= 0.0 ? QString::number(residual, 'f', 2) : QString());
    table_->item(i, kReason)->setText(reason);
    table_->item(i, kReason)->setToolTip(reason);
  }
  filling_ = false;
  table_->resizeColumnsToContents();
  UpdateChart();
  UpdateCoverage();
}

void CalibrationPanel::UpdateChart() {
  auto* chart = new QChart;
  chart->legend()->setAlignment(Qt::AlignBottom);
  chart->setTitle(solved() ? tr("Residual per view (RMS %1 px)").arg(rmsPx(), 0, 'f', 2)
                           : tr("Residual per view (solve to see them)"));
  used_bars_ = new QBarSet(tr("used"));
  unused_bars_ = new QBarSet(tr("not used"));
  used_bars_->setColor(QColor(0x3a, 0x7b, 0xd5));
  unused_bars_->setColor(QColor(0xb0, 0xb0, 0xb0));
  QStringList names;
  double top = 1.0;
  for (int i = 0; i < viewCount(); ++i) {
    const double r = std::max(0.0, residualPx(i));
    const bool used = solved() && usedInFit(i);
    *used_bars_ << (used ? r : 0.0);
    *unused_bars_ << (used ? 0.0 : r);
    top = std::max(top, r * 1.1);
    names << ToQString(state_->Name(i));
  }
  auto* series = new QStackedBarSeries;
  series->append(used_bars_);
  series->append(unused_bars_);
  chart->addSeries(series);
  auto* x = new QBarCategoryAxis;
  x->append(names);
  x->setLabelsAngle(-90);
  QFont small = x->labelsFont();
  small.setPointSizeF(small.pointSizeF() * 0.8);
  x->setLabelsFont(small);
  auto* y = new QValueAxis;
  y->setRange(0.0, top);
  y->setTitleText(tr("px"));
  chart->addAxis(x, Qt::AlignBottom);
  chart->addAxis(y, Qt::AlignLeft);
  series->attachAxis(x);
  series->attachAxis(y);
  // Click a bar to see its view; double-click to exclude it (or take it back) and solve again.
  for (QBarSet* set : {used_bars_, unused_bars_}) {
    connect(set, &QBarSet::clicked, this, [this](int index) { SelectView(index); });
    connect(set, &QBarSet::doubleClicked, this,
            [this](int index) { SetExcluded(index, !isExcluded(index)); });
  }
  QChart* old = chart_view_->chart();
  chart_view_->setChart(chart);
  delete old;
}

void CalibrationPanel::UpdateCoverage() {
  std::vector<calibration::ViewParameters> params;
  try {
    const auto board = calibration::ParseBoard(
        state_->detected_with.empty() ? board_->text().toStdString() : state_->detected_with,
        square_->value());
    for (int i = 0; i < viewCount(); ++i) {
      if (!usedInFit(i)) continue;
      if (mode_ == Mode::kThermalToRgb) {
        const auto& v = state_->Views()[i];
        params.push_back(
            calibration::ParametersOf(v.rgb_corners, board, state_->detected.rgb_size));
      } else {
        params.push_back(calibration::ParametersOf(state_->views[i].detection.corners, board,
                                                   state_->views[i].image_size));
      }
    }
  } catch (const InputError&) {
    params.clear();
  }
  const calibration::Coverage c = calibration::CoverageOf(params);
  for (int i = 0; i < 4; ++i) {
    coverage_[i]->setValue(static_cast<int>(std::lround(100.0 * c.progress[i])));
    coverage_[i]->setFormat(QStringLiteral("%p%"));
  }
}

void CalibrationPanel::SelectView(int view) {
  if (view < 0 || view >= viewCount()) return;
  if (table_->currentRow() != view) {
    table_->setCurrentCell(view, kName);  // ShowView follows from currentCellChanged
  } else {
    ShowView(view);
  }
}

void CalibrationPanel::ShowView(int view) {
  if (view < 0 || view >= viewCount()) return;
  selected_ = view;
  calibration::BoardSpec board;
  try {
    board = calibration::ParseBoard(state_->detected_with, square_->value());
  } catch (const InputError&) {
  }
  auto show = [](ImageView* view, const QImage& image, const QString& caption) {
    view->setToolTip(caption);
    if (image.isNull()) {
      view->SetPlaceholder(caption);
    } else {
      view->SetImage(image);
    }
  };
  if (mode_ == Mode::kThermalToRgb) {
    const auto& pair = state_->pairs[view];
    const auto& v = state_->Views()[view];
    rgb_image_ = WithCorners(pair.rgb, false, board, v.rgb_corners);
    thermal_image_ = WithCorners(pair.thermal, true, board, v.thermal_detected);
    show(rgb_view_, rgb_image_,
         v.rgb_found ? tr("RGB %1: corners").arg(ToQString(v.name)) : ToQString(v.reason));
    show(thermal_view_, thermal_image_,
         v.thermal_found
             ? tr("Thermal %1: corners (%2)").arg(ToQString(v.name), ToQString(v.thermal_method))
             : ToQString(v.reason));
    caption_->setText(
        tr("%1 - RGB: %2; thermal: %3%4")
            .arg(ToQString(v.name), Found(v.rgb_found, v.rgb_corners.size()),
                 Found(v.thermal_found, v.thermal_detected.size()),
                 v.reason.empty() ? QString() : tr(". Not used: %1").arg(ToQString(v.reason))));
  } else {
    const auto& d = state_->views[view].detection;
    rgb_image_ = WithCorners(state_->images[view].image, false, board, d.corners);
    thermal_image_ = QImage();
    show(rgb_view_, rgb_image_,
         d.found ? tr("%1: corners").arg(ToQString(state_->Name(view))) : ToQString(d.reason));
    caption_->setText(tr("%1 - %2%3")
                          .arg(ToQString(state_->Name(view)), Found(d.found, d.corners.size()),
                               d.found ? QString() : tr(": %1").arg(ToQString(d.reason))));
    thermal_view_->SetPlaceholder(d.found ? tr("Board found (%1)").arg(ToQString(d.method))
                                          : tr("No board: %1").arg(ToQString(d.reason)));
  }
  UpdateOverlay();
}

void CalibrationPanel::UpdateOverlay() {
  overlay_image_ = QImage();
  const int view = selected_;
  if (view < 0 || view >= viewCount()) return;
  const double alpha = blend_->value() / 100.0;
  cv::Mat shown;
  QString caption;
  if (mode_ == Mode::kThermalToRgb && state_->solved) {
    const auto& pair = state_->pairs[view];
    const calibration::Registration registration(*state_->solved);
    const cv::Mat thermal = registration.WarpToRgb(ForDisplay(pair.thermal, true));
    cv::addWeighted(pair.rgb, 1.0 - alpha, thermal, alpha, 0.0, shown);
    caption = tr("Thermal warped onto RGB: edges should line up");
  } else if (mode_ == Mode::kIntrinsics && state_->intrinsics) {
    const cv::Mat image = ForDisplay(state_->images[view].image, false);
    cv::Mat undistorted;
    cv::undistort(image, undistorted, cv::Mat(state_->intrinsics->K),
                  state_->intrinsics->distortion);
    cv::addWeighted(image, 1.0 - alpha, undistorted, alpha, 0.0, shown);
    caption = tr("Undistorted over the original: board lines should be straight");
  }
  if (shown.empty()) {
    overlay_view_->SetPlaceholder(tr("Solve (or load a YAML) to check the fit here."));
    return;
  }
  overlay_image_ = ToQImage(shown);
  overlay_view_->setToolTip(caption);
  overlay_view_->SetImage(overlay_image_);
}

}  // namespace decant::ui
