#include "decant/dataset/pour_recorder.h"

#include <functional>
#include <utility>

#include <opencv2/core.hpp>

#include "decant/base/error.h"
#include "decant/dataset/async_writer.h"
#include "decant/dataset/label_layer.h"

namespace decant::dataset {
namespace fs = std::filesystem;

struct PourRecorder::Impl {
  SequenceMeta meta;
  // The queue is declared after the writer, so it is destroyed first: it drains into a writer that
  // is still there.
  std::unique_ptr<SequenceWriter> writer;
  std::unique_ptr<AsyncSequenceWriter> async;
  std::unique_ptr<ControlLogWriter> control_log;
  std::unique_ptr<EstimatesWriter> estimates;
  bool labels = false;  // opened with the labels' provenance: frames may bring labels
  int frames = 0;
  double last_time_s = 0.0;
  int retimed_frames = 0;
};

PourRecorder::PourRecorder(fs::path dir, SequenceMeta meta, const PourRecorderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Validate();
  Impl& p = *impl_;
  p.labels = options.labels.has_value();
  p.meta = std::move(meta);
  const fs::path target_mesh = TakeTargetMesh(p.meta);
  p.writer = std::make_unique<SequenceWriter>(std::move(dir), p.meta, options.writer);
  const fs::path& seq = p.writer->dir();
  if (!target_mesh.empty())
    CopyIntoSequence(seq, target_mesh, p.meta.truth["target_mesh"].get<std::string>());
  if (!options.calibration.empty()) {
    std::error_code ec;
    fs::copy_file(options.calibration, seq / "calibration.yaml",
                  fs::copy_options::overwrite_existing, ec);
    if (ec)
      throw InputError("'" + options.calibration.string() + "': cannot copy into the sequence (" +
                       ec.message() + ")");
    p.meta.calibration = "calibration.yaml";
    p.writer->UpdateMeta(p.meta);
  }
  p.control_log = std::make_unique<ControlLogWriter>(seq);
  if (options.labels) WriteLabelsProvenance(LabelsDir(seq), *options.labels);
  if (!options.estimates_name.empty())
    p.estimates = std::make_unique<EstimatesWriter>(seq, options.estimates_name);
  // Last: once the queue's thread runs, nothing above can fail and leave it behind.
  p.async = std::make_unique<AsyncSequenceWriter>(p.writer.get(), options.max_queue);
}

void PourRecorderOptions::Validate() const {
  if (max_queue < 1) throw InputError("max_queue: expected >= 1 (a frame must fit)");
  if (!estimates_name.empty() && !IsInsideName(estimates_name + ".csv"))
    throw InputError("estimates_name '" + estimates_name + "': expected a file name");
}

PourRecorder::~PourRecorder() = default;

int PourRecorder::AddFrame(sensors::Frame frame, double time_s, cv::Mat labels,
                           EstimateRow estimate) {
  Impl& p = *impl_;
  if (!labels.empty() && (labels.type() != CV_8UC1 || !p.labels))
    throw InputError("frame " + std::to_string(p.frames) +
                     (p.labels ? ": labels must be 8-bit, one channel"
                               : ": labels given, but the recorder was opened without their "
                                 "provenance (PourRecorderOptions::labels)"));
  if (p.frames > 0 && time_s <= p.last_time_s) {
    time_s = p.last_time_s + 1e-3;
    ++p.retimed_frames;
  }
  p.last_time_s = time_s;
  const int index = p.frames;
  frame.index = index;
  frame.time_s = time_s;
  // The labels are encoded and written on the queue's thread, once the frame is in place; the
  // image is shared, not copied, on the loop's thread.
  std::function<void()> write_labels;
  if (!labels.empty()) {
    write_labels = [labels = std::move(labels), file = LabelsDir(dir()) / FrameFileName(index)] {
      WriteLabel(file, labels);
    };
  }
  p.async->Push(std::move(frame), std::move(write_labels));
  // Counted once queued, so that frames() is frames.csv's even when the estimate's row below
  // cannot be written.
  ++p.frames;
  if (p.estimates) {
    estimate.index = index;
    estimate.time_s = time_s;
    p.estimates->Append(estimate);
  }
  return index;
}

void PourRecorder::AddControl(ControlRow row) {
  row.frame = impl_->frames - 1;
  impl_->control_log->Append(row);
}

void PourRecorder::Finish(nlohmann::json outcome, double target_ml) {
  Impl& p = *impl_;
  p.async->Finish();
  outcome["retimed_frames"] = p.retimed_frames;
  p.meta.producer["outcome"] = std::move(outcome);
  p.meta.target_ml = target_ml;
  p.writer->UpdateMeta(p.meta);
}

const fs::path& PourRecorder::dir() const {
  return impl_->writer->dir();
}

int PourRecorder::frames() const {
  return impl_->frames;
}

}  // namespace decant::dataset
