// Inside the learning module only: a training run's checkpoint in its model directory
// (checkpoint.pt, checkpoint_optimizer.pt, checkpoint.json), shared by the trainers. Each file is
// written whole and renamed, so a run killed mid-save keeps its previous checkpoint; a resume is
// refused, with the reason, when the options (other than the iteration count) or the data differ.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <torch/torch.h>

#include <nlohmann/json.hpp>
#include "decant/learning/detector_training.h"

namespace decant::learning {

struct TrainingProgressState {
  int iteration = 0;
  double seconds = 0.0;
  std::vector<double> loss;
};

class Checkpoint {
 public:
  Checkpoint(std::filesystem::path model_dir, nlohmann::json options, std::string data_hash);

  void Save(torch::nn::Module& module, torch::optim::Optimizer& optimizer,
            const std::mt19937_64& rng, const TrainingProgressState& state) const;
  // Restores the module, optimizer and generator; throws InputError (naming the file) when
  // there is no checkpoint, it cannot be read, or it was made with other options or data.
  TrainingProgressState Restore(torch::nn::Module& module, torch::optim::Optimizer& optimizer,
                                std::mt19937_64& rng) const;
  // Restore, into a result: its iterations, seconds and losses, marked resumed.
  void Resume(torch::nn::Module& module, torch::optim::Optimizer& optimizer, std::mt19937_64& rng,
              DetectorTrainResult& result) const;

 private:
  std::filesystem::path dir_;
  nlohmann::json options_;
  std::string data_hash_;
};

// Reads `file` (torch::save's format) into `module`. Any failure inside libtorch becomes an
// InputError naming the file and saying what the weights should fit (`expected`): its c10::Error
// (weights of another shape), and the std::runtime_error its type parser throws for a corrupt
// archive (found by fuzzing: tests/fuzz/fuzz_weights.cpp).
void LoadWeights(torch::nn::Module& module, const std::filesystem::path& file,
                 const std::string& expected);

// How many parameters `module` has, and a stable hash of their values ("fnv1a64:..."): what
// DetectorNet's and VolumeNet's parameter_count and WeightsHash report.
std::int64_t ParameterCount(const torch::nn::Module& module);
std::string ParametersHash(const torch::nn::Module& module);

// What libtorch says went wrong, without its C++ backtrace, at most 300 characters.
std::string TorchMessage(const std::exception& e);

// The iterations every trainer shares, from result.iterations up to `iterations`: `step` runs one
// (pre-training while below `pretrain_iterations`) and returns its loss; `checkpoint` is called
// every `checkpoint_every_s` and once at the end, cancelled or not; progress after each.
void RunTraining(int iterations, int pretrain_iterations, double checkpoint_every_s,
                 const std::function<double(bool pretraining)>& step,
                 const std::function<void()>& checkpoint,
                 const std::function<void(const DetectorTrainProgress&)>& progress,
                 const std::atomic<bool>* cancel, DetectorTrainResult& result);

}  // namespace decant::learning
