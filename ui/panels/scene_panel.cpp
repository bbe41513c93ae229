#include "ui/panels/scene_panel.h"

#include <QLabel>
#include <QSlider>
#include <QVBoxLayout>
#include <cmath>

#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/pipeline.h"
#include "ui/conversions.h"
#include "ui/models/volume_series.h"
#include "ui/widgets/scene_view.h"

namespace decant::ui {

ScenePanel::ScenePanel(QWidget* parent)
    : QWidget(parent),
      series_(std::make_unique<VolumeSeries>()),
      view_(new SceneView(this)),
      slider_(new QSlider(Qt::Horizontal, this)),
      status_(new QLabel(tr("Open a sequence to see it in 3D: the depth camera's points, the "
                            "table, the located container and the liquid's surface."),
                         this)) {
  status_->setWordWrap(true);
  slider_->setEnabled(false);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(view_, 1);
  layout->addWidget(slider_);
  layout->addWidget(status_);
  connect(slider_, &QSlider::valueChanged, this, &ScenePanel::ShowFrame);
}

ScenePanel::~ScenePanel() = default;

int ScenePanel::frameCount() const {
  return reader_ ? reader_->frame_count() : 0;
}
int ScenePanel::currentFrame() const {
  return slider_->value();
}

bool ScenePanel::Open(const QString& directory) {
  try {
    auto reader = std::make_unique<dataset::SequenceReader>(directory.toStdString());
    if (reader->frame_count() == 0) throw InputError("no frames");
    auto container = eval::SequenceContainer(*reader, FindResourceDir());
    context_ = std::make_unique<eval::SequenceContext>(directory.toStdString(), container);
    *series_ = LoadVolumeSeries(directory.toStdString());
    reader_ = std::move(reader);
  } catch (const std::exception& e) {
    status_->setText(tr("Cannot show %1 in 3D: %2").arg(directory, ToQString(e.what())));
    return false;
  }
  slider_->setEnabled(true);
  slider_->setRange(0, reader_->frame_count() - 1);
  slider_->setValue(0);
  ShowFrame(0);
  return true;
}

void ScenePanel::ShowFrame(int index) {
  if (!reader_ || index < 0 || index >= reader_->frame_count()) return;
  if (slider_->value() != index) slider_->setValue(index);
  Scene3d scene;
  const auto& meta = reader_->meta();
  try {
    const sensors::Frame f = reader_->ReadFrame(index, dataset::kRgb | dataset::kDepth);
    // The depth image in the world, every 4th pixel, coloured from RGB (registered to it).
    const sensors::Camera& cam = meta.depth;
    const Eigen::Vector3d axis = cam.X_WC.rotation().col(2);
    const bool registered = f.rgb.size() == f.depth_mm.size();
    for (int v = 0; v < f.depth_mm.rows; v += 4) {
      for (int u = 0; u < f.depth_mm.cols; u += 4) {
        const int mm = f.depth_mm.at<std::uint16_t>(v, u);
        if (mm == 0) continue;
        const Eigen::Vector3d ray = cam.RayDirection_W(u, v);
        const double along = mm * meta.depth_unit_m / ray.dot(axis);
        scene.points.push_back((cam.Origin_W() + ray * along).cast<float>());
        if (registered) {
          const cv::Vec3b c = f.rgb.at<cv::Vec3b>(v, u);
          scene.colours.push_back({c[2], c[1], c[0]});
        }
      }
    }
  } catch (const std::exception& e) {
    status_->setText(tr("Frame %1: %2").arg(index).arg(ToQString(e.what())));
    return;
  }
  QString text = tr("frame %1 of %2 · %3 points")
                     .arg(index + 1)
                     .arg(reader_->frame_count())
                     .arg(scene.points.size());
  liquid_height_m_ = -1.0;
  const auto& located = context_->located();
  if (located.ok()) {
    const Eigen::Isometry3d& X_WR = located.X_WR;
    // The table under the container, its normal turned into the world (towards the camera).
    Eigen::Vector3d n_W = meta.depth.X_WC.rotation() * located.plane_C.head<3>();
    if (n_W.z() < 0.0) n_W = -n_W;
    scene.table_centre = X_WR.translation();
    scene.table_normal = n_W;
    const auto& solid = context_->container().solid();
    for (const auto& p : solid.vertices)
      scene.mesh_vertices.push_back(X_WR * p);
    scene.mesh_triangles = solid.triangles;
    // The liquid: the volume the sequence gives at this frame, as a height in the cavity.
    double ml = std::nan("");
    QString from;
    if (index < static_cast<int>(series_->groundtruth_ml.size())) {
      ml = series_->groundtruth_ml[index];
      from = tr("ground truth");
    } else if (!series_->estimates_ml.empty() &&
               index < static_cast<int>(series_->estimates_ml.begin()->second.size())) {
      ml = series_->estimates_ml.begin()->second[index];
      from = ToQString(series_->estimates_ml.begin()->first);
    } else if (index < static_cast<int>(series_->truth_ml.size())) {
      ml = series_->truth_ml[index];
      from = tr("simulated truth");
    }
    const auto& cavity = context_->container().cavity();
    if (std::isfinite(ml) && ml > 0.5) {
      const double h = cavity.HeightForVolumeM(std::min(ml, cavity.capacity_ml()));
      // The cavity's radius at that height: where its surface crosses the plane, measured from
      // the rim's centre.
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const auto& r : cavity.rim_points())
        centre += r;
      centre /= std::max<std::size_t>(1, cavity.rim_points().size());
      double radius = 0.0;
      const auto& mesh = cavity.surface();
      for (const auto& t : mesh.triangles) {
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d& a = mesh.vertices[t[k]];
          const Eigen::Vector3d& b = mesh.vertices[t[(k + 1) % 3]];
          if ((a.z() - h) * (b.z() - h) > 0.0 || a.z() == b.z()) continue;
          const Eigen::Vector3d p = a + (b - a) * ((h - a.z()) / (b.z() - a.z()));
          radius = std::max(radius, std::hypot(p.x() - centre.x(), p.y() - centre.y()));
        }
      }
      scene.liquid_centre = X_WR * Eigen::Vector3d(centre.x(), centre.y(), h);
      scene.liquid_radius_m = radius;
      liquid_height_m_ = h - cavity.floor_height_m();
      text += tr(" · liquid %1 (%2) at %3 mm above the floor")
                  .arg(FormatMl(ml, 0), from)
                  .arg(liquid_height_m_ * 1000.0, 0, 'f', 1);
    }
  } else {
    text += tr(" · container not located: %1").arg(ToQString(located.message));
  }
  scene.view_from = meta.rgb.X_WC;
  view_->SetScene(scene);
  if (!view_->hasGl() && !view_->isVisible()) {
    // Nothing to draw with yet; the view says so when shown without OpenGL.
  }
  status_->setText(text);
}

}  // namespace decant::ui
