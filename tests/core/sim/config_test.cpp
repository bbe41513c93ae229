#include "decant/sim/config.h"

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::sim {
namespace {

TEST(SimConfig, DefaultsAreValidAndRoundTripThroughJson) {
  const SimConfig defaults;
  EXPECT_NO_THROW(defaults.Validate());
  const SimConfig back = SimConfig::FromJson(defaults.ToJson(), "test");
  EXPECT_EQ(back.ToJson(), defaults.ToJson());
}

TEST(SimConfig, PartialFilesKeepDefaults) {
  const SimConfig c = SimConfig::FromJson(
      nlohmann::json::parse(R"({"liquid": {"discharge_coefficient": 0.6}})"), "test");
  EXPECT_DOUBLE_EQ(c.liquid.discharge_coefficient.min, 0.6);
  EXPECT_DOUBLE_EQ(c.liquid.discharge_coefficient.max, 0.6);
  EXPECT_EQ(c.rig.rgb.width, 640);
}

TEST(SimConfig, BadFieldsAreNamed) {
  EXPECT_THROW_WITH(
      SimConfig::FromJson(nlohmann::json::parse(R"({"liquid": {"discharge": 0.6}})"), "cfg.json"),
      InputError, "cfg.json", "liquid.discharge", "unknown");
  EXPECT_THROW_WITH(
      SimConfig::FromJson(nlohmann::json::parse(R"({"noise": {"rgb_sigma": "loud"}})"), "cfg.json"),
      InputError, "noise.rgb_sigma");
  EXPECT_THROW_WITH(SimConfig::FromJson(nlohmann::json::parse(
                                            R"({"liquid": {"discharge_coefficient": [0.9, 0.5]}})"),
                                        "cfg.json"),
                    InputError, "discharge_coefficient", "min <= max");
  EXPECT_THROW_WITH(
      SimConfig::FromJson(nlohmann::json::parse(R"({"rig": {"frame_rate_hz": -30}})"), "cfg.json"),
      InputError, "frame_rate_hz");
  EXPECT_THROW_WITH(SimConfig::FromJson(nlohmann::json::parse(R"({"lighting": {}})"), "cfg.json"),
                    InputError, "lighting", "unknown");
  EXPECT_THROW_WITH(SimConfig::Load("/nonexistent/sim.json"), InputError, "cannot open");
}

}  // namespace
}  // namespace decant::sim

namespace decant::sim {
namespace {

TEST(SimConfig, ShippedDefaultsFileMatchesTheBuiltInDefaults) {
  const SimConfig shipped =
      SimConfig::Load((testing::ResourceDir() / "sim" / "default.json").string());
  EXPECT_EQ(shipped.ToJson(), SimConfig{}.ToJson())
      << "regenerate with: decant-cli sim config > resources/sim/default.json";
}

}  // namespace
}  // namespace decant::sim
