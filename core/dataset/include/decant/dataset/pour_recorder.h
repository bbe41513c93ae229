// Everything a pour writes into its sequence, in one object: the frames and their images (through
// a bounded queue on a thread of its own, so the control loop never waits on a PNG encoder), the
// labels the live detector made with their provenance, control.csv and the live estimates, and
// meta.json with the pour's outcome at the end. The engine hands it what happened; which file
// and which column each thing goes to is decided here.
//
// Whatever stops a pour, what was recorded stays readable: the destructor, without Finish, still
// writes every queued frame, and meta.json then says what it said at the start (no outcome).
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "decant/dataset/derived_files.h"
#include "decant/dataset/sequence.h"

namespace decant::dataset {

struct PourRecorderOptions {
  WriterOptions writer;
  std::size_t max_queue = 90;  // frames waiting to be written before AddFrame blocks
  // Copied into the sequence as calibration.yaml (meta.json names it) when set.
  std::filesystem::path calibration;
  // The live labels' provenance (labels/labels.json), when the pour writes labels.
  std::optional<LabelsProvenance> labels;
  // The live estimates go to estimates/<estimates_name>.csv; none when empty.
  std::string estimates_name;

  void Validate() const;  // throws InputError naming the field
};

class PourRecorder {
 public:
  // Creates the sequence at `dir` (WriterOptions::overwrite as for SequenceWriter), with the
  // target's mesh (SequenceMeta::truth's "target_mesh": a file outside the sequence is copied in)
  // and the calibration copied in, and opens control.csv and the estimates. Throws InputError
  // naming the field or the file that could not be made; nothing is left open then, though a
  // sequence begun before the failure (meta.json, frames.csv's header) stays, as a recording
  // killed at its start would leave it.
  PourRecorder(std::filesystem::path dir, SequenceMeta meta, const PourRecorderOptions& options);
  ~PourRecorder();
  PourRecorder(const PourRecorder&) = delete;
  PourRecorder& operator=(const PourRecorder&) = delete;

  // Queues a frame recorded at `time_s` (since the pour began) with the labels the detector made
  // of it (CV_8UC1, or empty for none; only when opened with their provenance) and the filter's
  // estimate after it. The recorder numbers
  // the frames 0, 1, 2, … and keeps their times increasing: a frame whose time is not after the
  // last one's (two that reached the loop together) is recorded 1 ms after it, and counted in
  // the outcome's "retimed_frames". `estimate`'s index and time are set to the frame's. Blocks
  // while the queue is full; throws the first error of the writing thread, or InputError when
  // the estimates row cannot be written; nothing is recorded of a frame refused for its labels.
  // The labels' pixels are shared with the caller until written (cv::Mat's reference): a caller
  // makes a new image each frame and does not write into one it gave. Returns the frame's index.
  int AddFrame(sensors::Frame frame, double time_s, cv::Mat labels, EstimateRow estimate);
  // One control tick. Its `frame` is set to the latest recorded frame (-1 before the first).
  void AddControl(ControlRow row);
  // Waits for every queued frame, then rewrites meta.json with `outcome` (and the recorder's own
  // "retimed_frames") as its producer's "outcome" and `target_ml` as the pour's target. Throws
  // the writing thread's first error.
  void Finish(nlohmann::json outcome, double target_ml);

  const std::filesystem::path& dir() const;
  // Queued so far: frames.csv's rows once Finish returns without an error. After a write error
  // (which comes back on a later AddFrame or on Finish) it counts frames that were not written.
  int frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace decant::dataset
