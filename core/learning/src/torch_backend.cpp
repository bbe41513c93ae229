// The plugin's backend (backend.h): what is not defined beside the networks and trainers, and the
// one symbol libdecant_learning_torch.so exports.
#include "torch_backend.h"

#include <algorithm>
#include <thread>

#include <torch/torch.h>

namespace decant::learning {

void TorchBackend::SetThreads(int threads) const {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads);
}

const Backend& TheBackend() {
  static const TorchBackend backend;
  return backend;
}

const Backend* LoadedBackend() {
  return &TheBackend();
}

void SetThreads(int threads) {
  TheBackend().SetThreads(threads);
}

}  // namespace decant::learning

extern "C" __attribute__((visibility("default"))) const decant::learning::Backend*
decant_learning_torch_backend(const char** build_id) {
  *build_id = DECANT_BACKEND_ID;
  return &decant::learning::TheBackend();
}
