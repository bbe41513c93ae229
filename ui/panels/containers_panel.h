// The container catalogue: each container's capacity and rim height, its fill curve, and a
// volume-to-height look-up, as the estimator's fill-height table uses it.
#pragma once

#include <QWidget>
#include <vector>

#include "decant/geometry/container.h"

class QDoubleSpinBox;
class QLabel;
class QTableWidget;

namespace decant::ui {

class FillCurveChart;

class ContainersPanel : public QWidget {
  Q_OBJECT

 public:
  explicit ContainersPanel(QWidget* parent = nullptr);

  // Shows these containers; `error` (if not empty) explains why some could not be loaded.
  void SetContainers(std::vector<geometry::Container> containers, const QString& error = {});

  int containerCount() const { return static_cast<int>(containers_.size()); }
  QTableWidget* table() const { return table_; }
  FillCurveChart* chart() const { return chart_; }
  QDoubleSpinBox* volumeInput() const { return volume_; }
  QLabel* heightReadout() const { return height_; }

 private Q_SLOTS:
  void OnSelectionChanged();
  void UpdateHeight();

 private:
  std::vector<geometry::Container> containers_;
  QTableWidget* table_;
  FillCurveChart* chart_;
  QDoubleSpinBox* volume_;
  QLabel* height_;
  QLabel* message_;
};

}  // namespace decant::ui
