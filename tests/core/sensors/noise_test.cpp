// The sensor noise's description: checked by field, carried through JSON unchanged, shared by
// those who ask for the same, and nothing when it is zero. (Its spread and its determinism in
// seed and frame are in dataset/sequence_test's SensorNoise tests.)
#include "decant/sensors/noise.h"

#include <cstdint>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::sensors {
namespace {

SensorNoise Some() {
  SensorNoise n;
  n.seed = 18446744073709551615ull;  // the largest: seeds are 64-bit
  n.rgb_sigma_levels = 2.5;
  n.depth_scale = 1.0;
  n.thermal_sigma_counts = 30.0;
  return n;
}

TEST(SensorNoise, RoundTripsThroughJsonWithItsModelVersion) {
  const nlohmann::json j = Some().ToJson();
  EXPECT_EQ(j["model_version"], SensorNoise::kModelVersion);
  EXPECT_EQ(SensorNoise::FromJson(j, "meta 'm.json'"), Some());
  EXPECT_EQ(SensorNoise::FromJson(nlohmann::json::parse(j.dump()), "m"), Some());
}

TEST(SensorNoise, RefusesEachFieldOutOfRangeByName) {
  auto refused = [](const char* field, double value, const char* range) {
    nlohmann::json j = Some().ToJson();
    j[field] = value;
    EXPECT_THROW_WITH(SensorNoise::FromJson(j, "meta 'm.json'"), InputError, "meta 'm.json'", field,
                      range);
  };
  refused("rgb_sigma_levels", 65.0, "0..64");
  refused("rgb_sigma_levels", -0.5, "0..64");
  refused("depth_scale", 10.5, "0..10");
  refused("thermal_sigma_counts", 10001.0, "0..10000");
  nlohmann::json j = Some().ToJson();
  j["seed"] = -1;
  EXPECT_THROW_WITH(SensorNoise::FromJson(j, "m"), InputError, "seed", "non-negative integer");
  j = Some().ToJson();
  j.erase("depth_scale");
  EXPECT_THROW_WITH(SensorNoise::FromJson(j, "m"), InputError, "sensor_noise.depth_scale");
  SensorNoise bad = Some();
  bad.thermal_sigma_counts = std::nan("");
  EXPECT_THROW_WITH(bad.Validate("sim config"), InputError, "sim config",
                    "sensor_noise.thermal_sigma_counts");
  EXPECT_THROW(SensorNoiseModel{bad}, InputError);
}

TEST(SensorNoiseModel, ZeroNoiseChangesNothingAndAbsentImagesAreSkipped) {
  const SensorNoiseModel model(SensorNoise{});
  cv::Mat rgb(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)), depth(8, 8, CV_16UC1, cv::Scalar(700)),
      thermal(8, 8, CV_16UC1, cv::Scalar(30000));
  const cv::Mat rgb0 = rgb.clone(), depth0 = depth.clone(), thermal0 = thermal.clone();
  model.Apply(3, &rgb, &depth, &thermal);
  EXPECT_EQ(cv::norm(rgb, rgb0, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(depth, depth0, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(thermal, thermal0, cv::NORM_INF), 0.0);
  cv::Mat none;
  const SensorNoiseModel noisy(Some());
  EXPECT_NO_THROW(noisy.Apply(0, nullptr, &none, nullptr));  // a rig with no thermal camera
  EXPECT_TRUE(none.empty());
}

TEST(SensorNoiseModel, IsSharedByThoseWhoAskForTheSameNoise) {
  const auto a = SensorNoiseModel::Shared(Some());
  const auto b = SensorNoiseModel::Shared(Some());
  SensorNoise other = Some();
  other.seed = 1;
  const auto c = SensorNoiseModel::Shared(other);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_NE(a.get(), c.get());
  EXPECT_EQ(a->noise(), Some());
  EXPECT_EQ(c->noise(), other);
}

// 64-bit FNV-1a of an image's bytes.
std::uint64_t Fnv1a(const cv::Mat& image) {
  std::uint64_t h = 14695981039346656037ull;
  const auto* p = image.ptr<unsigned char>();
  for (std::size_t i = 0; i < image.total() * image.elemSize(); ++i)
    h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// A noise-free recording is read back with its noise regenerated from the seed in meta.json, so
// the noise of a model version is a contract with every recording made: it must come out the
// same, bit for bit, whatever is done to make it faster. These are model 1's images of frame 7,
// as its first implementation made them: every depth reading (0 to 65535 once each: the clamps
// at both ends, a missing reading kept missing), every RGB level, every thermal count.
TEST(SensorNoiseModel, RegeneratesModelOnesNoiseBitForBit) {
  ASSERT_EQ(SensorNoise::kModelVersion, 1);
  cv::Mat depth(256, 256, CV_16UC1), thermal(256, 256, CV_16UC1), rgb(256, 256, CV_8UC3);
  for (int i = 0; i < 65536; ++i) {
    depth.at<std::uint16_t>(i / 256, i % 256) = static_cast<std::uint16_t>(i);
    thermal.at<std::uint16_t>(i / 256, i % 256) = static_cast<std::uint16_t>(65535 - i);
    rgb.at<cv::Vec3b>(i / 256, i % 256) = cv::Vec3b(i % 256, (i / 256) % 256, (i * 7) % 256);
  }
  SensorNoise wide = Some();
  wide.depth_scale = 7.5;  // the clamp at 1 mm is reached from near readings
  for (const auto& [noise, depth_hash, rgb_hash, thermal_hash] :
       {std::tuple{Some(), 15914247030829119800ull, 3504390668772866778ull, 3204275092097660854ull},
        std::tuple{wide, 1057994633654875979ull, 3504390668772866778ull, 3204275092097660854ull}}) {
    cv::Mat d = depth.clone(), t = thermal.clone(), c = rgb.clone();
    SensorNoiseModel(noise).Apply(7, &c, &d, &t);
    EXPECT_EQ(d.at<std::uint16_t>(0, 0), 0) << "a missing reading stays missing";
    EXPECT_GT(cv::norm(d, depth, cv::NORM_INF), 0.0);
    EXPECT_EQ(Fnv1a(d), depth_hash);
    EXPECT_EQ(Fnv1a(c), rgb_hash);
    EXPECT_EQ(Fnv1a(t), thermal_hash);
  }
}

}  // namespace
}  // namespace decant::sensors
