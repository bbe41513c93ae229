// A recorded sequence in 3D, frame by frame: the depth camera's point cloud (in RGB colours), the
// table plane and the container as the locator found them, and the liquid's surface at the
// volume the sequence says (its ground truth, else an estimate, else the simulated truth).
#pragma once

#include <QWidget>
#include <memory>

class QLabel;
class QSlider;

namespace decant::dataset {
class SequenceReader;
}
namespace decant::eval {
class SequenceContext;
}

namespace decant::ui {

class SceneView;
struct VolumeSeries;

class ScenePanel : public QWidget {
  Q_OBJECT

 public:
  explicit ScenePanel(QWidget* parent = nullptr);
  ~ScenePanel() override;

  // Locates the container in the first depth frame (about a second) and shows frame 0.
  bool Open(const QString& directory);
  int frameCount() const;
  int currentFrame() const;
  SceneView* view() const { return view_; }
  QLabel* status() const { return status_; }
  // The liquid's height above the container's floor shown now, m; -1 when none.
  double liquidHeightM() const { return liquid_height_m_; }

 public Q_SLOTS:
  void ShowFrame(int index);

 private:
  std::unique_ptr<dataset::SequenceReader> reader_;
  std::unique_ptr<eval::SequenceContext> context_;
  std::unique_ptr<VolumeSeries> series_;
  SceneView* view_;
  QSlider* slider_;
  QLabel* status_;
  double liquid_height_m_ = -1.0;
};

}  // namespace decant::ui
