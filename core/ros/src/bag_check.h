// Inside the ROS module: what rosbag's reader would trust, checked before it reads. rosbag 1.15
// takes lengths and offsets from the file and allocates or indexes by them unchecked: a 40 KB bag
// whose connection record claims a 4 GB header makes it allocate 4 GB (found by fuzzing,
// tests/fuzz/fuzz_rosbag.cpp). So ImportBag walks the records first, and checks each message's
// array lengths before ROS's deserialiser resizes an array to a length the bytes do not hold.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace decant::ros_backend {

// Throws InputError, naming the bag, the byte and what was expected, unless `bag` is an
// unencrypted rosbag 2.0 file whose every record fits in the file (and every record inside a
// chunk, uncompressed, bz2 or lz4, fits in its chunk), whose chunks are at most 1 GiB
// uncompressed, and whose index names only chunks and message records that exist.
void CheckBagStructure(const std::filesystem::path& bag);

// Throws InputError naming `where` unless `bytes` is a serialised message of `type` whose strings
// and arrays fit in it, for the types ImportBag reads (sensor_msgs/Image, sensor_msgs/JointState,
// std_msgs/Float64, std_msgs/String); any other type is not checked.
void CheckSerialisedMessage(std::string_view type, std::string_view bytes,
                            const std::string& where);

}  // namespace decant::ros_backend
