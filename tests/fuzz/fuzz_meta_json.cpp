// meta.json of a recorded sequence, read as `decant-cli dataset info` and the GUI read it.
#include "decant/dataset/sequence.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("seq/meta.json", decant::fuzz::Bytes(data, size));
  scratch.Write("seq/frames.csv",
                "index,time_s,wrist_angle_rad,wrist_velocity_rad_s,scale_ml\n0,0,0,0,0\n");
  decant::fuzz::ExpectOnlyInputErrors([&] {
    const decant::dataset::SequenceReader reader(scratch.dir() / "seq");
    (void)reader.duration_s();
    (void)reader.ReadFrame(0);  // no images: must be refused, whatever the meta says
  });
  return 0;
}
