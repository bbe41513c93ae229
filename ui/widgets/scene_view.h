// The rig in 3D (VTK inside a QOpenGLWidget, as DESIGN.md says; Debian's VTK Qt widget is built
// for Qt5): the depth camera's point cloud in the world, the table plane, the located container's
// mesh, and the liquid's surface at the estimated height, with a trackball camera (left drag
// turns, right drag or the wheel zooms, middle drag pans). VTK stays behind a pimpl here.
//
// Without OpenGL (QT_QPA_PLATFORM=offscreen has none, and a QOpenGLWidget there crashes its window)
// no OpenGL widget is made and the view says so in its place; the scene is still built, and
// sceneActors() reports what it holds.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <QWidget>
#include <array>
#include <memory>
#include <optional>
#include <vector>

namespace decant::ui {

struct Scene3d {
  std::vector<Eigen::Vector3f> points;               // world frame, m
  std::vector<std::array<std::uint8_t, 3>> colours;  // RGB per point (or empty)
  // The table: a square of `table_half_size_m` around `table_centre` with normal `table_normal`.
  std::optional<Eigen::Vector3d> table_centre;
  Eigen::Vector3d table_normal = Eigen::Vector3d::UnitZ();
  double table_half_size_m = 0.3;
  // The located container, its mesh in the world.
  std::vector<Eigen::Vector3d> mesh_vertices;
  std::vector<Eigen::Vector3i> mesh_triangles;
  // The liquid's surface: a disc at `liquid_centre`, normal up, of `liquid_radius_m`.
  std::optional<Eigen::Vector3d> liquid_centre;
  double liquid_radius_m = 0.0;
  // Where the 3D camera starts: a camera pose X_WC (+Z forward, +Y down), as the rig's.
  std::optional<Eigen::Isometry3d> view_from;
};

class SceneView : public QWidget {
  Q_OBJECT

 public:
  explicit SceneView(QWidget* parent = nullptr);
  ~SceneView() override;

  void SetScene(const Scene3d& scene);
  // Points, table, container, liquid: which of the four the scene has.
  int sceneActors() const;
  bool hasGl() const { return gl_ != nullptr; }
  // Renders (when there is a context) and reads the picture back.
  QImage Render();

 private:
  friend class GlSurface;
  struct Vtk;
  std::unique_ptr<Vtk> vtk_;
  class GlSurface* gl_ = nullptr;  // the OpenGL widget, when this platform has OpenGL
};

}  // namespace decant::ui
