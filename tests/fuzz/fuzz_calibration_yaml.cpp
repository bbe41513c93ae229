// The thermal-to-RGB calibration YAML (OpenCV FileStorage) that meta.json and --calibration name.
#include "decant/calibration/thermal_to_rgb.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path =
      decant::fuzz::Scratch::Get().Fresh("calibration.yaml", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::calibration::ThermalCalibration::Load(path); });
  return 0;
}
