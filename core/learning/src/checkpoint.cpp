#include "checkpoint.h"

#include <algorithm>
#include <chrono>
#include <sstream>

#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/base/json_file.h"
#include "model_file.h"

namespace decant::learning {
namespace fs = std::filesystem;

Checkpoint::Checkpoint(fs::path model_dir, nlohmann::json options, std::string data_hash)
    : dir_(std::move(model_dir)), options_(std::move(options)), data_hash_(std::move(data_hash)) {}

void Checkpoint::Save(torch::nn::Module& module, torch::optim::Optimizer& optimizer,
                      const std::mt19937_64& rng, const TrainingProgressState& state) const {
  fs::create_directories(dir_);
  std::ostringstream rng_state, weights, adam;
  rng_state << rng;
  torch::serialize::OutputArchive module_archive, optimizer_archive;
  module.save(module_archive);
  optimizer.save(optimizer_archive);
  module_archive.save_to(weights);
  optimizer_archive.save_to(adam);
  WriteFileAtomically(dir_ / "checkpoint.pt", weights.str());
  WriteFileAtomically(dir_ / "checkpoint_optimizer.pt", adam.str());
  WriteFileAtomically(dir_ / "checkpoint.json", nlohmann::json{{"iteration", state.iteration},
                                                               {"seconds", state.seconds},
                                                               {"rng", rng_state.str()},
                                                               {"options", options_},
                                                               {"data_hash", data_hash_},
                                                               {"loss", state.loss}}
                                                        .dump() +
                                                    "\n");
}

TrainingProgressState Checkpoint::Restore(torch::nn::Module& module,
                                          torch::optim::Optimizer& optimizer,
                                          std::mt19937_64& rng) const {
  const fs::path json = dir_ / "checkpoint.json";
  if (!fs::is_regular_file(json))
    throw InputError("--resume: '" + json.string() + "' does not exist (nothing to resume)");
  const nlohmann::json ck = ReadJsonFile(json, "checkpoint");
  nlohmann::json saved = ck.value("options", nlohmann::json::object());
  nlohmann::json now = options_;
  saved.erase("iterations");
  now.erase("iterations");
  if (saved != now)
    throw InputError("--resume: '" + json.string() + "' was made with other options: " +
                     ck.value("options", nlohmann::json::object()).dump());
  if (ck.value("data_hash", std::string()) != data_hash_)
    throw InputError("--resume: '" + json.string() +
                     "' was made on other data (its data hash differs)");
  TrainingProgressState state;
  std::string module_bytes, optimizer_bytes;
  try {
    module_bytes = ReadWeightsArchive(dir_ / "checkpoint.pt");
    optimizer_bytes = ReadWeightsArchive(dir_ / "checkpoint_optimizer.pt");
  } catch (const InputError& e) {
    throw InputError(std::string("--resume: ") + e.what());
  }
  try {
    torch::serialize::InputArchive module_archive, optimizer_archive;
    module_archive.load_from(module_bytes.data(), module_bytes.size());
    optimizer_archive.load_from(optimizer_bytes.data(), optimizer_bytes.size());
    module.load(module_archive);
    optimizer.load(optimizer_archive);
    std::istringstream(ck.at("rng").get<std::string>()) >> rng;
    state.iteration = ck.at("iteration").get<int>();
    state.seconds = ck.at("seconds").get<double>();
    state.loss = ck.at("loss").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError("--resume: '" + json.string() + "': " + e.what());
  } catch (const std::exception& e) {  // c10::Error, or the archive reader's runtime_error
    throw InputError("--resume: checkpoint in '" + dir_.string() +
                     "' cannot be read: " + TorchMessage(e));
  }
  return state;
}

std::string TorchMessage(const std::exception& e) {
  const auto* c10 = dynamic_cast<const c10::Error*>(&e);
  return std::string(c10 ? c10->what_without_backtrace() : e.what()).substr(0, 300);
}

void LoadWeights(torch::nn::Module& module, const fs::path& file, const std::string& expected) {
  // Read and checked once: libtorch's reader trusts the archive's structure.
  const std::string bytes = ReadWeightsArchive(file);
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    module.load(archive);
  } catch (const std::exception& e) {
    throw InputError("'" + file.string() + "': weights do not fit " + expected + ": " +
                     TorchMessage(e));
  }
}

void Checkpoint::Resume(torch::nn::Module& module, torch::optim::Optimizer& optimizer,
                        std::mt19937_64& rng, DetectorTrainResult& result) const {
  TrainingProgressState restored = Restore(module, optimizer, rng);
  result.iterations = restored.iteration;
  result.seconds = restored.seconds;
  result.loss = std::move(restored.loss);
  result.resumed = true;
  result.resumed_from = result.iterations;
}

void RunTraining(int iterations, int pretrain_iterations, double checkpoint_every_s,
                 const std::function<double(bool pretraining)>& step,
                 const std::function<void()>& checkpoint,
                 const std::function<void(const DetectorTrainProgress&)>& progress,
                 const std::atomic<bool>* cancel, DetectorTrainResult& result) {
  using Clock = std::chrono::steady_clock;
  auto last_checkpoint = Clock::now();
  const auto run_start = Clock::now();
  const int first = result.iterations;
  while (result.iterations < iterations) {
    if (cancel && cancel->load()) {
      result.cancelled = true;
      break;
    }
    const auto t0 = Clock::now();
    const bool pretraining = result.iterations < pretrain_iterations;
    result.loss.push_back(step(pretraining));
    ++result.iterations;
    result.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    if (std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >=
        checkpoint_every_s) {
      checkpoint();
      last_checkpoint = Clock::now();
    }
    if (progress) {
      DetectorTrainProgress p;
      p.iteration = result.iterations;
      p.iterations = iterations;
      const int n = std::min<int>(20, static_cast<int>(result.loss.size()));
      for (int k = 0; k < n; ++k)
        p.loss += result.loss[result.loss.size() - 1 - k] / n;
      const double wall = std::chrono::duration<double>(Clock::now() - run_start).count();
      p.iterations_per_s = (result.iterations - first) / std::max(1e-9, wall);
      p.eta_s = (iterations - result.iterations) / std::max(1e-9, p.iterations_per_s);
      p.pretraining = pretraining;
      progress(p);
    }
  }
  checkpoint();
  result.seconds_per_iteration = result.iterations > 0 ? result.seconds / result.iterations : 0.0;
}

std::int64_t ParameterCount(const torch::nn::Module& module) {
  std::int64_t n = 0;
  for (const auto& p : module.parameters())
    n += p.numel();
  return n;
}

std::string ParametersHash(const torch::nn::Module& module) {
  Fnv1a h;
  for (const auto& p : module.parameters()) {
    const torch::Tensor t = p.detach().contiguous();
    h.Mix(t.data_ptr(), static_cast<std::size_t>(t.numel()) * t.element_size());
  }
  return h.Hex();
}

}  // namespace decant::learning
