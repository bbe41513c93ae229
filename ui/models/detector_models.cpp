#include "ui/models/detector_models.h"

#include <QDir>
#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <exception>

#include "decant/base/resources.h"

namespace decant::ui {

std::vector<DetectorModel> ShippedDetectors() {
  std::vector<DetectorModel> out;
  QDir root;
  try {
    root = QDir(QString::fromStdString((FindResourceDir() / "models").string()));
  } catch (const std::exception&) {
    return out;
  }
  for (const QString& name : root.entryList(QDir::Dirs | QDir::NoDotAndDotDot, QDir::Name)) {
    QFile file(root.filePath(name + QStringLiteral("/model.json")));
    if (!file.open(QIODevice::ReadOnly)) continue;
    const QJsonObject j = QJsonDocument::fromJson(file.readAll()).object();
    if (j.value(QStringLiteral("kind")).toString() != QStringLiteral("detector")) continue;
    const QString arch = j.value(QStringLiteral("arch")).toString();
    const QString what = arch == QStringLiteral("lstm") ? QStringLiteral("LSTM-CNN")
                         : arch == QStringLiteral("mf") ? QStringLiteral("multi-frame CNN")
                                                        : QStringLiteral("single-frame CNN");
    out.push_back(
        {QStringLiteral("%1 (%2, colour only)").arg(what, name), arch, root.filePath(name)});
  }
  return out;
}

}  // namespace decant::ui
