#include "ui/panels/containers_panel.h"

#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QTableWidget>
#include <QVBoxLayout>

#include "ui/conversions.h"
#include "ui/models/fill_curve.h"
#include "ui/widgets/fill_curve_chart.h"

namespace decant::ui {
namespace {

QTableWidgetItem* Cell(const QString& text, bool number = false) {
  auto* item = new QTableWidgetItem(text);
  item->setFlags(item->flags() & ~Qt::ItemIsEditable);
  if (number) item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
  return item;
}

}  // namespace

ContainersPanel::ContainersPanel(QWidget* parent)
    : QWidget(parent),
      table_(new QTableWidget(0, 5, this)),
      chart_(new FillCurveChart(this)),
      volume_(new QDoubleSpinBox(this)),
      height_(new QLabel(this)),
      message_(new QLabel(this)) {
  table_->setHorizontalHeaderLabels(
      {tr("id"), tr("name"), tr("role"), tr("capacity"), tr("rim height")});
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->verticalHeader()->hide();
  table_->setSortingEnabled(false);

  volume_->setSuffix(tr(" ml"));
  volume_->setDecimals(1);
  volume_->setSingleStep(10.0);
  volume_->setToolTip(tr("A volume of liquid; the readout shows the height it fills to"));
  message_->setWordWrap(true);
  message_->setStyleSheet(QStringLiteral("color: #a33;"));
  message_->hide();

  auto* lookup = new QFormLayout;
  lookup->addRow(tr("Volume:"), volume_);
  lookup->addRow(tr("Fills to:"), height_);

  auto* left = new QVBoxLayout;
  left->addWidget(table_, 1);
  left->addLayout(lookup);
  left->addWidget(message_);
  auto* layout = new QHBoxLayout(this);
  layout->addLayout(left, 1);
  layout->addWidget(chart_, 1);

  connect(table_, &QTableWidget::itemSelectionChanged, this, &ContainersPanel::OnSelectionChanged);
  connect(volume_, &QDoubleSpinBox::valueChanged, this, &ContainersPanel::UpdateHeight);
}

void ContainersPanel::SetContainers(std::vector<geometry::Container> containers,
                                    const QString& error) {
  containers_ = std::move(containers);
  table_->setRowCount(static_cast<int>(containers_.size()));
  for (int row = 0; row < static_cast<int>(containers_.size()); ++row) {
    const auto& c = containers_[row];
    table_->setItem(row, 0, Cell(ToQString(c.definition().id)));
    table_->setItem(row, 1, Cell(ToQString(c.definition().name)));
    table_->setItem(row, 2, Cell(ToQString(c.definition().role)));
    table_->setItem(row, 3, Cell(FormatMl(c.cavity().capacity_ml()), true));
    table_->setItem(
        row, 4,
        Cell(QStringLiteral("%1 mm").arg(c.cavity().rim_height_m() * 1000.0, 0, 'f', 1), true));
    table_->item(row, 0)->setData(Qt::DecorationRole, ToQColor(c.definition().colours.outer));
  }
  message_->setVisible(!error.isEmpty());
  message_->setText(error);
  if (!containers_.empty()) table_->selectRow(0);
}

void ContainersPanel::OnSelectionChanged() {
  const auto rows = table_->selectionModel()->selectedRows();
  if (rows.isEmpty()) return;
  const auto& c = containers_.at(rows.front().row());
  chart_->SetCurve(ToQString(c.definition().name), SampleFillCurve(c.cavity(), 64),
                   ToQColor(c.definition().colours.outer));
  volume_->setRange(0.0, c.cavity().capacity_ml());
  UpdateHeight();
}

void ContainersPanel::UpdateHeight() {
  const auto rows = table_->selectionModel()->selectedRows();
  if (rows.isEmpty()) {
    height_->clear();
    return;
  }
  const auto& cavity = containers_.at(rows.front().row()).cavity();
  const double h = cavity.HeightForVolumeM(std::min(volume_->value(), cavity.capacity_ml()));
  height_->setText(tr("%1 mm above the base (rim at %2 mm)")
                       .arg(h * 1000.0, 0, 'f', 1)
                       .arg(cavity.rim_height_m() * 1000.0, 0, 'f', 1));
}

}  // namespace decant::ui
