#include <algorithm>
#include <fstream>
#include <map>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>

#include "bag_check.h"
#include "decant/base/error.h"
#include "decant/dataset/sequence.h"
#include "decant/ros/bag_io.h"
#include "image_conversions.h"

namespace decant::ros_backend {
namespace fs = std::filesystem;
namespace {

const char* kRigTopic = "/decant/rig";
const char* kJoint = "right_w2";

// Messages of one image topic, by stamp.
using Images = std::vector<std::pair<double, sensor_msgs::Image::ConstPtr>>;

sensor_msgs::Image::ConstPtr Nearest(const Images& v, double t, double tolerance) {
  auto it =
      std::lower_bound(v.begin(), v.end(), t, [](const auto& a, double x) { return a.first < x; });
  sensor_msgs::Image::ConstPtr best;
  double gap = tolerance;
  for (auto c : {it, it == v.begin() ? it : std::prev(it)}) {
    if (c == v.end()) continue;
    if (std::abs(c->first - t) <= gap) {
      gap = std::abs(c->first - t);
      best = c->second;
    }
  }
  return best;
}

}  // namespace

void BagImportOptions::Validate() const {
  if (!(sync_tolerance_s > 0.0 && sync_tolerance_s <= 1.0))
    throw InputError("--sync-tolerance-s " + std::to_string(sync_tolerance_s) +
                     ": expected (0, 1]");
}

BagImportResult ImportBag(const fs::path& bag_path, const fs::path& out,
                          const BagImportOptions& o) {
  o.Validate();
  if (!fs::exists(bag_path)) throw InputError("bag '" + bag_path.string() + "': no such file");
  CheckBagStructure(bag_path);  // before rosbag, which trusts the lengths it reads
  rosbag::Bag bag;
  try {
    bag.open(bag_path.string(), rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw InputError("bag '" + bag_path.string() + "': " + e.what());
  }
  const RosTopics& t = o.topics;
  // ROS's deserialiser resizes an array to the length a message states before it checks the
  // bytes: check a message of a type read here first.
  std::vector<std::uint8_t> raw;
  // The type is told by its md5sum, as instantiate<T>() tells it, not by the connection's type
  // name, which a bag may give as anything.
  auto type_of = [](const rosbag::MessageInstance& m) -> std::string {
    const std::string& md5 = m.getMD5Sum();
    if (md5 == ros::message_traits::MD5Sum<sensor_msgs::Image>::value()) return "sensor_msgs/Image";
    if (md5 == ros::message_traits::MD5Sum<sensor_msgs::JointState>::value())
      return "sensor_msgs/JointState";
    if (md5 == ros::message_traits::MD5Sum<std_msgs::Float64>::value()) return "std_msgs/Float64";
    if (md5 == ros::message_traits::MD5Sum<std_msgs::String>::value()) return "std_msgs/String";
    return m.getDataType();
  };
  auto check = [&](const rosbag::MessageInstance& m) {
    raw.resize(m.size());
    ros::serialization::OStream stream(raw.data(), static_cast<std::uint32_t>(raw.size()));
    m.write(stream);
    CheckSerialisedMessage(type_of(m),
                           std::string_view(reinterpret_cast<const char*>(raw.data()), raw.size()),
                           "bag '" + bag_path.string() + "', topic " + m.getTopic());
  };
  Images rgb, depth, thermal;
  std::vector<std::pair<double, std::pair<double, double>>> joints;  // stamp, (angle, velocity)
  std::vector<std::pair<double, double>> scale;                      // receive time, ml
  std::string rig_text;
  // What rosbag and ROS's deserialiser throw for what the checks above do not cover (a field
  // missing from a record, a message shorter than its type) is a refusal of the bag.
  try {
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{
                               t.rgb, t.depth, t.thermal, t.joint_states, t.scale, kRigTopic}));
    for (const rosbag::MessageInstance& m : view) {
      const std::string& topic = m.getTopic();
      check(m);
      if (topic == kRigTopic) {
        if (auto s = m.instantiate<std_msgs::String>()) rig_text = s->data;
      } else if (topic == t.joint_states) {
        if (auto j = m.instantiate<sensor_msgs::JointState>()) {
          for (std::size_t i = 0; i < j->name.size() && i < j->position.size(); ++i) {
            if (j->name[i] == kJoint) {
              joints.push_back({j->header.stamp.toSec(),
                                {j->position[i], i < j->velocity.size() ? j->velocity[i] : 0.0}});
            }
          }
        }
      } else if (topic == t.scale) {
        if (auto s = m.instantiate<std_msgs::Float64>())
          scale.push_back({m.getTime().toSec(), s->data});
      } else if (auto image = m.instantiate<sensor_msgs::Image>()) {
        Images& dest = topic == t.rgb ? rgb : topic == t.depth ? depth : thermal;
        dest.push_back({image->header.stamp.toSec(), image});
      }
    }
  } catch (const rosbag::BagException& e) {
    throw InputError("bag '" + bag_path.string() + "': " + e.what());
  } catch (const ros::Exception& e) {
    throw InputError("bag '" + bag_path.string() + "': " + e.what());
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {  // what the checks above missed: still a refusal of the bag
    throw InputError("bag '" + bag_path.string() + "': cannot be read: " + e.what());
  }
  for (Images* v : {&rgb, &depth, &thermal})
    std::sort(v->begin(), v->end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::sort(joints.begin(), joints.end());
  if (rgb.empty()) throw InputError("bag '" + bag_path.string() + "': no images on " + t.rgb);
  // The rig.
  std::string where = "the bag's " + std::string(kRigTopic) + " topic";
  if (!o.rig_file.empty()) {
    std::ifstream in(o.rig_file);
    if (!in) throw InputError("rig '" + o.rig_file + "': cannot read");
    rig_text.assign(std::istreambuf_iterator<char>(in), {});
    where = o.rig_file;
  }
  if (rig_text.empty())
    throw InputError("bag '" + bag_path.string() + "': no " + kRigTopic +
                     " topic; give the rig's cameras with --rig meta.json");
  dataset::SequenceMeta meta;
  try {
    meta = dataset::SequenceMeta::FromJson(nlohmann::json::parse(rig_text), where);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("rig (" + where + "): " + e.what());
  }
  meta.producer = {{"name", "decant import-bag"}, {"bag", fs::absolute(bag_path).string()}};
  meta.truth = nlohmann::json::object();  // a bag carries no simulator truth
  meta.sensor_noise.reset();              // nor noise-free images: its frames are as read
  meta.sensor_noise_runs.reset();
  meta.calibration.clear();
  dataset::WriterOptions wo;
  wo.overwrite = o.overwrite;
  dataset::SequenceWriter writer(out, meta, wo);
  BagImportResult r;
  const double t0 = rgb.front().first;
  for (std::size_t k = 0; k < rgb.size(); ++k) {
    const double stamp = rgb[k].first;
    const auto d = Nearest(depth, stamp, o.sync_tolerance_s);
    const auto h = meta.has_thermal ? Nearest(thermal, stamp, o.sync_tolerance_s) : nullptr;
    if (!d || (meta.has_thermal && !h)) {
      ++r.unmatched;
      continue;
    }
    sensors::Frame f;
    f.index = r.frames;
    f.time_s = stamp - t0;
    f.rgb = ToMat(*rgb[k].second);
    f.depth_mm = ToMat(*d);
    if (h) f.thermal = ToMat(*h);
    auto j = std::upper_bound(joints.begin(), joints.end(),
                              std::make_pair(stamp + 1e-6, std::make_pair(1e300, 1e300)));
    if (j != joints.begin()) {
      --j;
      f.wrist_angle_rad = j->second.first;
      f.wrist_velocity_rad_s = j->second.second;
    }
    auto s = std::upper_bound(scale.begin(), scale.end(), std::make_pair(stamp + 1e-6, 1e300));
    if (s != scale.begin() && stamp - std::prev(s)->first < 0.5) f.scale_ml = std::prev(s)->second;
    writer.Append(f);
    ++r.frames;
    r.duration_s = f.time_s;
    if (o.progress) o.progress(static_cast<int>(k + 1), static_cast<int>(rgb.size()));
  }
  if (r.frames == 0)
    throw InputError("bag '" + bag_path.string() +
                     (meta.has_thermal ? "': no RGB image had a depth and a thermal image within "
                                       : "': no RGB image had a depth image within ") +
                     std::to_string(o.sync_tolerance_s) + " s");
  return r;
}

void ExportBag(const fs::path& sequence, const fs::path& bag_path, const RosTopics& t) {
  const dataset::SequenceReader reader(sequence);
  rosbag::Bag bag;
  try {
    bag.open(bag_path.string(), rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw InputError("bag '" + bag_path.string() + "': " + e.what());
  }
  // Stamps start at 1 s: ROS time 0 means "no stamp".
  const ros::Time start(1.0);
  std_msgs::String rig;
  // The bag carries the frames as read, noise and all: its rig names no noise to add again.
  dataset::SequenceMeta rig_meta = reader.meta();
  rig_meta.sensor_noise.reset();
  rig_meta.sensor_noise_runs.reset();
  rig.data = rig_meta.ToJson().dump();
  bag.write(kRigTopic, start, rig);
  for (int i = 0; i < reader.frame_count(); ++i) {
    const sensors::Frame f =
        reader.ReadFrame(i, dataset::kRgb | dataset::kDepth | dataset::kThermal);
    const ros::Time stamp = start + ros::Duration(f.time_s);
    auto write = [&](const std::string& topic, const cv::Mat& m, const char* enc, const char* id) {
      sensor_msgs::Image msg = FromMat(m, enc);
      msg.header.stamp = stamp;
      msg.header.seq = static_cast<unsigned>(i);
      msg.header.frame_id = id;
      bag.write(topic, stamp, msg);
    };
    write(t.rgb, f.rgb, "16UC1", "camera_rgb_optical_frame");
    write(t.depth, f.depth_mm, "16UC1", "camera_rgb_optical_frame");
    if (!f.thermal.empty()) write(t.thermal, f.thermal, "mono16", "thermal_optical_frame");
    sensor_msgs::JointState j;
    j.header.stamp = stamp;
    j.name = {kJoint};
    j.position = {f.wrist_angle_rad};
    j.velocity = {f.wrist_velocity_rad_s};
    bag.write(t.joint_states, stamp, j);
    if (f.scale_ml) {
      std_msgs::Float64 s;
      s.data = *f.scale_ml;
      bag.write(t.scale, stamp, s);
    }
  }
  bag.close();
}

}  // namespace decant::ros_backend
