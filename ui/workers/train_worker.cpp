#include "ui/workers/train_worker.h"

#include <QDir>
#include <QStandardPaths>
#include <filesystem>

#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/detection.h"

namespace decant::ui {

QString UserModelsDir() {
  return QStandardPaths::writableLocation(QStandardPaths::AppLocalDataLocation) +
         QStringLiteral("/models");
}

TrainWorker::TrainWorker(QObject* parent) : QObject(parent) {}

TrainWorker::~TrainWorker() {
  cancel_ = true;
  if (thread_.joinable()) thread_.join();
}

void TrainWorker::Cancel() {
  cancel_ = true;
}

bool TrainWorker::Start(const QStringList& sequences, const QString& model_dir,
                        const learning::DetectorTrainOptions& options) {
  if (running_) return false;
  if (thread_.joinable()) thread_.join();
  cancel_ = false;
  running_ = true;
  std::vector<std::filesystem::path> dirs;
  for (const QString& s : sequences)
    dirs.emplace_back(s.toStdString());
  const std::filesystem::path out = model_dir.toStdString();
  thread_ = std::thread([this, dirs, out, options] {
    QString error;
    bool cancelled = false;
    try {
      std::vector<learning::DetectorSequence> data;
      nlohmann::json ids = nlohmann::json::array();
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        if (cancel_) break;
        const dataset::SequenceReader probe(dirs[i]);
        const eval::SequenceContext context(dirs[i],
                                            eval::SequenceContainer(probe, FindResourceDir()));
        if (!context.has_labels())
          throw InputError("sequence '" + dirs[i].string() + "': no labels (label it first)");
        data.push_back(eval::LoadDetectorFrames(context, options.net.input_size_px));
        ids.push_back(dirs[i].filename().string());
        Q_EMIT loading(static_cast<int>(i + 1), static_cast<int>(dirs.size()));
      }
      if (cancel_) {
        cancelled = true;
      } else {
        learning::DetectorNet net(options.net, options.seed);
        const learning::DetectorTrainResult r = learning::TrainDetector(
            net, data, options, out, false,
            [this](const learning::DetectorTrainProgress& p) {
              Q_EMIT progress(p.iteration, p.iterations, p.loss, p.iterations_per_s);
            },
            &cancel_);
        cancelled = r.cancelled;
        if (!cancelled)
          net.Save(out, {{"name", out.filename().string()},
                         {"dataset",
                          {{"sequences", ids}, {"data_hash", learning::DetectorDataHash(data)}}},
                         {"labels", "effective labels: corrected where corrected, else thermal"},
                         {"training", options.ToJson()},
                         {"iterations", r.iterations},
                         {"seconds", r.seconds},
                         {"trained_in", "the Decant window's Dataset tab"}});
      }
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
    running_ = false;
    Q_EMIT finished(QString::fromStdString(out.string()), error, cancelled);
  });
  return true;
}

}  // namespace decant::ui
