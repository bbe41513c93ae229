#include "decant/sensors/noise.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <mutex>

#include <nlohmann/json.hpp>

#include "decant/base/cpu_clones.h"
#include "decant/base/error.h"
#include "decant/base/json_fields.h"

namespace decant::sensors {
namespace {

constexpr std::uint64_t kTableSize = 1u << 20;
constexpr std::uint64_t kRgbSalt = 0x52474231ULL, kDepthSalt = 0x44455031ULL,
                        kThermalSalt = 0x54484d31ULL;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Where frame `frame`'s stream starts reading the table.
std::uint64_t Start(std::uint64_t seed, std::uint64_t salt, int frame) {
  return SplitMix64(seed ^ salt ^
                    (0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(frame) + 1)));
}

void Check(double value, double hi, const std::string& where, const char* field) {
  if (!(value >= 0.0 && value <= hi)) {
    throw InputError(where + ": field 'sensor_noise." + field + "': " + std::to_string(value) +
                     "; expected 0.." + std::to_string(hi));
  }
}

}  // namespace

void SensorNoise::Validate(const std::string& where) const {
  Check(rgb_sigma_levels, 64.0, where, "rgb_sigma_levels");
  Check(depth_scale, 10.0, where, "depth_scale");
  Check(thermal_sigma_counts, 10000.0, where, "thermal_sigma_counts");
}

nlohmann::json SensorNoise::ToJson() const {
  return {{"model_version", kModelVersion},
          {"seed", seed},
          {"rgb_sigma_levels", rgb_sigma_levels},
          {"depth_scale", depth_scale},
          {"thermal_sigma_counts", thermal_sigma_counts}};
}

SensorNoise SensorNoise::FromJson(const nlohmann::json& j, const std::string& where) {
  const JsonFields f(j, where, "sensor_noise");
  const int version = f.Integer("model_version");
  if (version != kModelVersion) {
    f.Fail("model_version", std::to_string(kModelVersion) +
                                " (this Decant regenerates noise of "
                                "model " +
                                std::to_string(kModelVersion) + " only; the sequence has " +
                                std::to_string(version) + ")");
  }
  SensorNoise n;
  if (!f.Raw("seed").is_number_unsigned()) f.Fail("seed", "a non-negative integer");
  n.seed = f.Raw("seed").get<std::uint64_t>();
  n.rgb_sigma_levels = f.Number("rgb_sigma_levels");
  n.depth_scale = f.Number("depth_scale");
  n.thermal_sigma_counts = f.Number("thermal_sigma_counts");
  n.Validate(where);
  return n;
}

SensorNoiseModel::SensorNoiseModel(const SensorNoise& noise)
    : noise_(noise), normal_(kTableSize), rgb_(kTableSize), thermal_(kTableSize) {
  noise_.Validate("sensor noise");
  // Box-Muller on SplitMix64: the same table on every platform with IEEE doubles.
  std::uint64_t state = noise.seed ^ 0x5DEECE66DULL;
  for (std::uint64_t i = 0; i < kTableSize; i += 2) {
    state = SplitMix64(state);
    const double u1 = (static_cast<double>(state >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    state = SplitMix64(state);
    const double u2 = static_cast<double>(state >> 11) * 0x1.0p-53;  // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1));
    normal_[i] = static_cast<float>(r * std::cos(2.0 * M_PI * u2));
    normal_[i + 1] = static_cast<float>(r * std::sin(2.0 * M_PI * u2));
  }
  for (std::uint64_t i = 0; i < kTableSize; ++i) {
    rgb_[i] = static_cast<std::int16_t>(std::lround(noise_.rgb_sigma_levels * normal_[i]));
    thermal_[i] = static_cast<std::int32_t>(std::lround(noise_.thermal_sigma_counts * normal_[i]));
  }
}

std::shared_ptr<const SensorNoiseModel> SensorNoiseModel::Shared(const SensorNoise& noise) {
  static std::mutex mutex;
  static std::deque<std::shared_ptr<const SensorNoiseModel>> kept;
  std::lock_guard lock(mutex);
  for (const auto& m : kept) {
    if (m->noise() == noise) return m;
  }
  auto made = std::make_shared<const SensorNoiseModel>(noise);
  kept.push_front(made);
  if (kept.size() > 8) kept.pop_back();
  return made;
}

namespace {

// Calls f(i, n) for i in [0, count) with n the table entries from `start` on, wrapping: in runs
// that do not wrap, so the compiler can vectorise f.
template <typename T, typename F>
void Runs(const std::vector<T>& table, std::uint64_t start, std::size_t count, F&& f) {
  std::size_t done = 0;
  std::uint64_t k = start & (kTableSize - 1);
  while (done < count) {
    const std::size_t run = std::min<std::size_t>(count - done, kTableSize - k);
    f(done, run, table.data() + k);
    done += run;
    k = 0;
  }
}

}  // namespace

namespace {

// The per-element loops, each built for AVX2 beside any x86-64 (decant/base/cpu_clones.h: the
// same noise bit for bit; 0.65 -> 0.34 ms a frame, decant-bench-sim --benchmark_filter=Apply).
DECANT_AVX2_CLONES void AddRgb(std::uint8_t* __restrict q, const std::int16_t* __restrict add,
                               std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    q[i] = static_cast<std::uint8_t>(std::clamp(q[i] + add[i], 0, 255));
}

// Every pixel is computed and a missing reading (0) kept by a select, not a branch, and the clamp
// selects values (std::clamp selects references): with this file built -fno-trapping-math
// (CMakeLists.txt) GCC vectorises the loop, 1.7 -> 0.34 ms a frame, the same floats pixel for
// pixel (SensorNoiseModel.RegeneratesModelOnesNoiseBitForBit).
DECANT_AVX2_CLONES void AddDepth(std::uint16_t* __restrict q, const float* __restrict normal,
                                 float scale, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t reading = q[i];
    const float z = static_cast<float>(reading) * 0.001f;
    const float sd = scale * (0.0012f + 0.0019f * (z - 0.4f) * (z - 0.4f));
    float mm = 1000.0f * (z + sd * normal[i]);
    mm = mm < 1.0f ? 1.0f : mm;
    mm = 65535.0f < mm ? 65535.0f : mm;
    const auto noisy = static_cast<std::uint16_t>(static_cast<std::int32_t>(mm + 0.5f));
    q[i] = reading == 0 ? std::uint16_t{0} : noisy;
  }
}

DECANT_AVX2_CLONES void AddThermal(std::uint16_t* __restrict q, const std::int32_t* __restrict add,
                                   std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    q[i] = static_cast<std::uint16_t>(std::clamp(q[i] + add[i], 0, 65535));
}

}  // namespace

void SensorNoiseModel::Apply(int frame_index, cv::Mat* rgb, cv::Mat* depth_mm,
                             cv::Mat* thermal) const {
  if (rgb != nullptr && !rgb->empty() && noise_.rgb_sigma_levels > 0.0) {
    DECANT_DEMAND(rgb->type() == CV_8UC3 && rgb->isContinuous());
    std::uint8_t* p = rgb->ptr<std::uint8_t>();
    Runs(rgb_, Start(noise_.seed, kRgbSalt, frame_index), rgb->total() * 3,
         [p](std::size_t at, std::size_t n, const std::int16_t* add) { AddRgb(p + at, add, n); });
  }
  if (depth_mm != nullptr && !depth_mm->empty() && noise_.depth_scale > 0.0) {
    DECANT_DEMAND(depth_mm->type() == CV_16UC1 && depth_mm->isContinuous());
    std::uint16_t* p = depth_mm->ptr<std::uint16_t>();
    const float scale = static_cast<float>(noise_.depth_scale);
    Runs(normal_, Start(noise_.seed, kDepthSalt, frame_index), depth_mm->total(),
         [p, scale](std::size_t at, std::size_t n, const float* normal) {
           AddDepth(p + at, normal, scale, n);
         });
  }
  if (thermal != nullptr && !thermal->empty() && noise_.thermal_sigma_counts > 0.0) {
    DECANT_DEMAND(thermal->type() == CV_16UC1 && thermal->isContinuous());
    std::uint16_t* p = thermal->ptr<std::uint16_t>();
    Runs(thermal_, Start(noise_.seed, kThermalSalt, frame_index), thermal->total(),
         [p](std::size_t at, std::size_t n, const std::int32_t* add) {
           AddThermal(p + at, add, n);
         });
  }
}

}  // namespace decant::sensors
