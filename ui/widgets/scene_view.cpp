#include "ui/widgets/scene_view.h"

#include <QGuiApplication>
#include <QLabel>
#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLWidget>
#include <QVBoxLayout>
#include <QWheelEvent>

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDiskSource.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>
#include <vtkPlaneSource.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTransform.h>
#include <vtkTransformPolyDataFilter.h>
#include <vtkUnsignedCharArray.h>

namespace decant::ui {

struct SceneView::Vtk {
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkGenericRenderWindowInteractor> interactor;
  vtkNew<vtkInteractorStyleTrackballCamera> style;
  int actors = 0;
  bool camera_set = false;
};

namespace {

vtkSmartPointer<vtkActor> ActorOf(vtkPolyData* data) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(data);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  return actor;
}

}  // namespace

// The OpenGL surface VTK draws into; its context is Qt's.
class GlSurface : public QOpenGLWidget {
 public:
  explicit GlSurface(SceneView* view) : QOpenGLWidget(view), view_(view) {
    setFocusPolicy(Qt::StrongFocus);
  }
  ~GlSurface() override {
    if (initialised_) {
      makeCurrent();
      view_->vtk_->renderer->RemoveAllViewProps();
      view_->vtk_->window->Finalize();
      doneCurrent();
    }
  }
  bool initialised() const { return initialised_; }

 protected:
  void initializeGL() override {
    if (context() == nullptr || !context()->isValid()) return;
    auto& window = *view_->vtk_->window;
    window.SetOwnContext(false);
    window.SetFrameBlitModeToBlitToCurrent();
    window.OpenGLInitContext();
    initialised_ = true;
  }
  void resizeGL(int w, int h) override {
    const double r = devicePixelRatioF();
    view_->vtk_->window->SetSize(static_cast<int>(w * r), static_cast<int>(h * r));
    view_->vtk_->interactor->SetSize(static_cast<int>(w * r), static_cast<int>(h * r));
  }
  void paintGL() override {
    if (!initialised_) return;
    view_->vtk_->window->SetIsCurrent(true);
    view_->vtk_->window->Render();
  }
  // Qt's mouse to VTK's interactor: the trackball camera does the rest.
  void Position(QMouseEvent* e) {
    const double r = devicePixelRatioF();
    view_->vtk_->interactor->SetEventInformationFlipY(
        static_cast<int>(e->position().x() * r), static_cast<int>(e->position().y() * r),
        e->modifiers() & Qt::ControlModifier, e->modifiers() & Qt::ShiftModifier);
  }
  void mousePressEvent(QMouseEvent* e) override {
    Position(e);
    auto& it = *view_->vtk_->interactor;
    if (e->button() == Qt::LeftButton) it.LeftButtonPressEvent();
    if (e->button() == Qt::RightButton) it.RightButtonPressEvent();
    if (e->button() == Qt::MiddleButton) it.MiddleButtonPressEvent();
    update();
  }
  void mouseMoveEvent(QMouseEvent* e) override {
    Position(e);
    view_->vtk_->interactor->MouseMoveEvent();
    update();
  }
  void mouseReleaseEvent(QMouseEvent* e) override {
    Position(e);
    auto& it = *view_->vtk_->interactor;
    if (e->button() == Qt::LeftButton) it.LeftButtonReleaseEvent();
    if (e->button() == Qt::RightButton) it.RightButtonReleaseEvent();
    if (e->button() == Qt::MiddleButton) it.MiddleButtonReleaseEvent();
    update();
  }
  void wheelEvent(QWheelEvent* e) override {
    auto& it = *view_->vtk_->interactor;
    if (e->angleDelta().y() > 0) {
      it.MouseWheelForwardEvent();
    } else {
      it.MouseWheelBackwardEvent();
    }
    update();
  }

 private:
  SceneView* view_;
  bool initialised_ = false;
};

namespace {

// Whether this platform can give a widget an OpenGL context.
bool HaveOpenGl() {
  const QString platform = QGuiApplication::platformName();
  if (platform == QLatin1String("offscreen") || platform == QLatin1String("minimal")) return false;
  QOpenGLContext probe;
  return probe.create();
}

}  // namespace

SceneView::SceneView(QWidget* parent) : QWidget(parent), vtk_(std::make_unique<Vtk>()) {
  setMinimumSize(320, 240);
  vtk_->window->AddRenderer(vtk_->renderer);
  vtk_->renderer->SetBackground(0.12, 0.12, 0.14);
  // Opaque: Qt composes the widget's framebuffer with its alpha.
  vtk_->renderer->SetBackgroundAlpha(1.0);
  vtk_->window->SetAlphaBitPlanes(0);
  vtk_->interactor->SetRenderWindow(vtk_->window);
  vtk_->interactor->SetInteractorStyle(vtk_->style);
  vtk_->interactor->EnableRenderOff();  // Qt decides when to paint
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  if (!HaveOpenGl()) {
    auto* note = new QLabel(tr("The 3D view needs OpenGL, which this display (%1) does not "
                               "offer. Run Decant on a desktop, or under xvfb-run.")
                                .arg(QGuiApplication::platformName()),
                            this);
    note->setAlignment(Qt::AlignCenter);
    note->setWordWrap(true);
    layout->addWidget(note);
    return;
  }
  gl_ = new GlSurface(this);
  layout->addWidget(gl_);
  // The context is Qt's: VTK asks the widget to make it current.
  vtkNew<vtkCallbackCommand> make_current;
  make_current->SetClientData(gl_);
  // Only when it is not current already: QOpenGLWidget::makeCurrent also binds the widget's
  // framebuffer, behind the back of VTK's cache of the GL state. VTK makes its context current
  // while building its own framebuffers on the first render, so a rebind there had it attach its
  // textures to the widget's framebuffer (GL_FRAMEBUFFER_UNSUPPORTED from then on), and the view
  // showed uninitialised memory until a resize made Qt build a new one.
  make_current->SetCallback([](vtkObject*, unsigned long, void* gl, void*) {
    auto* surface = static_cast<GlSurface*>(gl);
    if (surface->context() != nullptr && QOpenGLContext::currentContext() == surface->context())
      return;
    surface->makeCurrent();
  });
  vtk_->window->AddObserver(vtkCommand::WindowMakeCurrentEvent, make_current);
  vtkNew<vtkCallbackCommand> is_current;
  is_current->SetClientData(gl_);
  is_current->SetCallback([](vtkObject*, unsigned long, void* gl, void* data) {
    auto* surface = static_cast<GlSurface*>(gl);
    *static_cast<bool*>(data) =
        surface->context() != nullptr && QOpenGLContext::currentContext() == surface->context();
  });
  vtk_->window->AddObserver(vtkCommand::WindowIsCurrentEvent, is_current);
}

SceneView::~SceneView() {
  delete gl_;  // finalises VTK's use of the context while both are there
  gl_ = nullptr;
}

QImage SceneView::Render() {
  return gl_ ? gl_->grabFramebuffer() : QImage();
}

int SceneView::sceneActors() const {
  return vtk_->actors;
}

void SceneView::SetScene(const Scene3d& scene) {
  auto& ren = *vtk_->renderer;
  ren.RemoveAllViewProps();
  vtk_->actors = 0;
  if (!scene.points.empty()) {
    vtkNew<vtkPoints> points;
    vtkNew<vtkCellArray> verts;
    vtkNew<vtkUnsignedCharArray> colours;
    colours->SetNumberOfComponents(3);
    colours->SetName("rgb");
    for (std::size_t i = 0; i < scene.points.size(); ++i) {
      const auto& p = scene.points[i];
      const vtkIdType id = points->InsertNextPoint(p.x(), p.y(), p.z());
      verts->InsertNextCell(1, &id);
      const auto c =
          i < scene.colours.size() ? scene.colours[i] : std::array<std::uint8_t, 3>{200, 200, 200};
      colours->InsertNextTuple3(c[0], c[1], c[2]);
    }
    vtkNew<vtkPolyData> cloud;
    cloud->SetPoints(points);
    cloud->SetVerts(verts);
    cloud->GetPointData()->SetScalars(colours);
    auto actor = ActorOf(cloud);
    actor->GetProperty()->SetPointSize(2.0);
    ren.AddActor(actor);
    ++vtk_->actors;
  }
  if (scene.table_centre) {
    vtkNew<vtkPlaneSource> plane;
    const Eigen::Vector3d n = scene.table_normal.normalized();
    // Two in-plane axes for the square's corners.
    const Eigen::Vector3d a = n.unitOrthogonal() * scene.table_half_size_m;
    const Eigen::Vector3d b = n.cross(a);
    // A few millimetres under the table's points: drawn on the same surface, the translucent
    // plane and the points fight for depth and the points come out in stripes.
    const Eigen::Vector3d c = *scene.table_centre - n * 0.004;
    Eigen::Vector3d origin = c - a - b, p1 = c + a - b, p2 = c - a + b;
    plane->SetOrigin(origin.data());
    plane->SetPoint1(p1.data());
    plane->SetPoint2(p2.data());
    plane->Update();
    auto actor = ActorOf(plane->GetOutput());
    actor->GetProperty()->SetColor(0.55, 0.45, 0.35);
    actor->GetProperty()->SetOpacity(0.35);
    ren.AddActor(actor);
    ++vtk_->actors;
  }
  if (!scene.mesh_vertices.empty() && !scene.mesh_triangles.empty()) {
    vtkNew<vtkPoints> points;
    for (const auto& v : scene.mesh_vertices)
      points->InsertNextPoint(v.x(), v.y(), v.z());
    vtkNew<vtkCellArray> triangles;
    for (const auto& t : scene.mesh_triangles) {
      const vtkIdType ids[3] = {t.x(), t.y(), t.z()};
      triangles->InsertNextCell(3, ids);
    }
    vtkNew<vtkPolyData> mesh;
    mesh->SetPoints(points);
    mesh->SetPolys(triangles);
    auto actor = ActorOf(mesh);
    actor->GetProperty()->SetColor(0.85, 0.75, 0.65);
    actor->GetProperty()->SetOpacity(0.45);
    ren.AddActor(actor);
    ++vtk_->actors;
  }
  if (scene.liquid_centre && scene.liquid_radius_m > 0.0) {
    vtkNew<vtkDiskSource> disc;
    disc->SetInnerRadius(0.0);
    disc->SetOuterRadius(scene.liquid_radius_m);
    disc->SetCircumferentialResolution(48);
    vtkNew<vtkTransform> place;
    place->Translate(scene.liquid_centre->data());
    vtkNew<vtkTransformPolyDataFilter> placed;
    placed->SetTransform(place);
    placed->SetInputConnection(disc->GetOutputPort());
    placed->Update();
    auto actor = ActorOf(placed->GetOutput());
    actor->GetProperty()->SetColor(0.1, 0.6, 1.0);
    ren.AddActor(actor);
    ++vtk_->actors;
  }
  if (!vtk_->camera_set && vtk_->actors > 0) {
    // Start where the rig's camera is (or above and in front), z up.
    vtkCamera* camera = ren.GetActiveCamera();
    if (scene.view_from) {
      const Eigen::Vector3d eye = scene.view_from->translation();
      const Eigen::Vector3d ahead = eye + scene.view_from->rotation().col(2);
      const Eigen::Vector3d up = -scene.view_from->rotation().col(1);
      camera->SetPosition(eye.data());
      camera->SetFocalPoint(ahead.data());
      camera->SetViewUp(up.data());
    } else {
      camera->SetPosition(0.0, -1.0, 0.8);
      camera->SetFocalPoint(0.0, 0.0, 0.0);
      camera->SetViewUp(0.0, 0.0, 1.0);
    }
    ren.ResetCamera();
    ren.ResetCameraClippingRange();
    vtk_->camera_set = true;
  }
  if (gl_) gl_->update();
}

}  // namespace decant::ui
