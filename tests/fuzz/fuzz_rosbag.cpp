// A rosbag given to `decant-cli import-bag`: ros_backend::ImportBag reads it with rosbag's own
// reader (the bag's header, index and chunks, plain, bz2 or lz4) and writes a sequence from its
// images, joint states, scale and /decant/rig topic. Seeds: a 3-frame simulated pour at 32x24,
// exported by `export-bag`, and the same bag after `rosbag compress --bz2` and `--lz4`.
#include "decant/ros/bag_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  const auto bag = scratch.Fresh("pour.bag", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::ros_backend::ImportBag(bag, scratch.dir() / "sequence"); });
  return 0;
}
