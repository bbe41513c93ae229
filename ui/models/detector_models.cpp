#include "ui/models/detector_models.h"

#include <QDir>
#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <exception>

#include "decant/base/resources.h"
#include "decant/learning/network_detector.h"
#include "ui/workers/train_worker.h"

namespace decant::ui {
namespace {
void AddDetectors(const QDir& root, std::vector<DetectorModel>* out);
void AddVolumeModels(const QDir& root, std::vector<VolumeModel>* out);

// resources/models, or empty where there are no shipped resources (a broken install): the user's
// own models still count.
std::filesystem::path ShippedModelsDir() {
  try {
    return FindResourceDir() / "models";
  } catch (const std::exception&) {
    return {};
  }
}
}  // namespace

std::vector<DetectorModel> ShippedDetectors() {
  std::vector<DetectorModel> out;
  if (const auto shipped = ShippedModelsDir(); !shipped.empty())
    AddDetectors(QDir(QString::fromStdString(shipped.string())), &out);
  AddDetectors(QDir(UserModelsDir()), &out);
  return out;
}

std::vector<VolumeModel> ShippedVolumeModels() {
  std::vector<VolumeModel> out;
  if (const auto shipped = ShippedModelsDir(); !shipped.empty())
    AddVolumeModels(QDir(QString::fromStdString(shipped.string())), &out);
  AddVolumeModels(QDir(UserModelsDir()), &out);
  return out;
}

namespace {
void AddVolumeModels(const QDir& root, std::vector<VolumeModel>* out) {
  const std::filesystem::path shipped = ShippedModelsDir();
  for (const QString& name : root.entryList(QDir::Dirs | QDir::NoDotAndDotDot, QDir::Name)) {
    QFile file(root.filePath(name + QStringLiteral("/model.json")));
    if (!file.open(QIODevice::ReadOnly)) continue;
    const QJsonObject j = QJsonDocument::fromJson(file.readAll()).object();
    if (j.value(QStringLiteral("kind")).toString() != QStringLiteral("volume")) continue;
    const QString arch = j.value(QStringLiteral("arch")).toString();
    const QString inputs = j.value(QStringLiteral("inputs")).toString();
    const QString what = arch == QStringLiteral("lstm") ? QStringLiteral("LSTM-CNN")
                         : arch == QStringLiteral("mf") ? QStringLiteral("multi-frame CNN")
                                                        : QStringLiteral("single-frame CNN");
    const QString on = inputs == QStringLiteral("rgb")     ? QStringLiteral("detections + colour")
                       : inputs == QStringLiteral("depth") ? QStringLiteral("detections + depth")
                                                           : QStringLiteral("detections");
    const std::filesystem::path detector =
        learning::TrainedDetector(root.filePath(name).toStdString(), shipped);
    out->push_back({QStringLiteral("model-free: %1 on %2 (%3)").arg(what, on, name),
                    j.value(QStringLiteral("variant")).toString(), root.filePath(name),
                    QString::fromStdString(detector.string())});
  }
}

void AddDetectors(const QDir& root, std::vector<DetectorModel>* out) {
  for (const QString& name : root.entryList(QDir::Dirs | QDir::NoDotAndDotDot, QDir::Name)) {
    QFile file(root.filePath(name + QStringLiteral("/model.json")));
    if (!file.open(QIODevice::ReadOnly)) continue;
    const QJsonObject j = QJsonDocument::fromJson(file.readAll()).object();
    if (j.value(QStringLiteral("kind")).toString() != QStringLiteral("detector")) continue;
    const QString arch = j.value(QStringLiteral("arch")).toString();
    const QString what = arch == QStringLiteral("lstm") ? QStringLiteral("LSTM-CNN")
                         : arch == QStringLiteral("mf") ? QStringLiteral("multi-frame CNN")
                                                        : QStringLiteral("single-frame CNN");
    out->push_back(
        {QStringLiteral("%1 (%2, colour only)").arg(what, name), arch, root.filePath(name)});
  }
}
}  // namespace

}  // namespace decant::ui
