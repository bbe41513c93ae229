// Outputs that appear whole or not at all. A command that writes several files or folders makes
// each under a temporary name beside its final path (same folder, so the rename is atomic) and
// puts them all in place with Commit() once everything was made; if it throws first, the
// destructor removes the temporaries, so a refusal half-way leaves nothing a later command could
// mistake for a result (a labels/ folder with 40 of 300 frames, a 22 MB bag without its end).
#pragma once

#include <filesystem>
#include <utility>
#include <vector>

namespace decant {

class StagedOutputs {
 public:
  // With `overwrite` false, Add() refuses a final path that already exists.
  explicit StagedOutputs(bool overwrite) : overwrite_(overwrite) {}
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  // The path to write instead of `final`: `<stem>.partial<ext>` beside it (the extension kept,
  // for writers that choose the format by it). Throws InputError naming `final` when it exists
  // and overwriting was not asked for; removes a stale temporary of an earlier run.
  std::filesystem::path Add(const std::filesystem::path& final);

  // Replaces each final path by its temporary (a folder's old contents go with it). Throws
  // InputError naming the path when a rename fails.
  void Commit();

 private:
  bool overwrite_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  // final, temp
  bool committed_ = false;
};

}  // namespace decant
