// The message set: every .lcm type has a class in the Java jar (so lcm-spy decodes every
// channel), and the C++ types round-trip with their nested and variable-length fields.
#include <gtest/gtest.h>
#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>
#include <jolt_msgs/task_targets_t.hpp>

#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  for (std::string part; std::getline(stream, part, separator);) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

TEST(LcmTypes, JarHoldsAClassForEveryType) {
  const std::vector<std::string> types = split(JOLT_LCM_TYPES, ',');
  ASSERT_GE(types.size(), 20u) << "the message set shrank: " << JOLT_LCM_TYPES;
  const std::string command = std::string(JAR_EXECUTABLE) + " tf " + JOLT_LCM_JAR;
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::set<std::string> entries;
  char line[512];
  while (fgets(line, sizeof(line), pipe) != nullptr) {
    std::string entry(line);
    while (!entry.empty() && (entry.back() == '\n' || entry.back() == '\r')) entry.pop_back();
    entries.insert(entry);
  }
  ASSERT_EQ(pclose(pipe), 0) << command;
  for (const std::string& type : types) {
    EXPECT_TRUE(entries.count("jolt_msgs/" + type + ".class")) << type << " missing in the jar";
  }
}

template <class Msg>
Msg roundTrip(const Msg& msg) {
  std::vector<uint8_t> buffer(msg.getEncodedSize());
  EXPECT_EQ(msg.encode(buffer.data(), 0, buffer.size()), static_cast<int>(buffer.size()));
  Msg decoded;
  EXPECT_EQ(decoded.decode(buffer.data(), 0, buffer.size()), static_cast<int>(buffer.size()));
  return decoded;
}

TEST(LcmTypes, SimTruthRoundTripsNestedRecords) {
  jolt_msgs::sim_truth_t truth{};
  truth.utime = 42;
  truth.num_objects = 1;
  truth.objects.resize(1);
  truth.objects[0].name = "box";
  truth.objects[0].orientation[0] = 1.0;
  truth.num_contacts = 0;
  truth.num_impacts = 1;
  truth.impacts.resize(1);
  truth.impacts[0].body1 = "pad";
  truth.impacts[0].body2 = "box";
  truth.impacts[0].impulse_normal = 3.5;
  truth.impacts[0].num_joints = 2;
  truth.impacts[0].joint_velocity_before = {0.1, 0.2};
  truth.impacts[0].joint_velocity_after = {0.0, -0.1};
  truth.num_joints = 2;
  truth.tau_actuator = {1, 2};
  truth.tau_contact = {3, 4};
  truth.velocity_bound_exceeded = {false, true};
  truth.torque_bound_exceeded = {false, false};
  truth.position_bound_exceeded = {true, false};
  truth.carried_torque_exceeded = {false, true};
  truth.carried_peak_exceeded = {true, false};
  truth.impacts[0].num_carried = 2;
  truth.impacts[0].carried_torque_average = {5.0, -6.0};
  truth.impacts[0].carried_torque_peak = {9.0, 11.0};
  truth.num_wrenches = 1;
  truth.wrenches.resize(1);
  truth.wrenches[0].body = "panda_link5";
  truth.wrenches[0].force[2] = -20.0;
  truth.wrenches[0].point_world[0] = 0.4;
  truth.wrenches[0].steps_left = 7;
  truth.tau_external = {0.5, -1.5};
  const jolt_msgs::sim_truth_t decoded = roundTrip(truth);
  EXPECT_EQ(decoded.wrenches[0].body, "panda_link5");
  EXPECT_DOUBLE_EQ(decoded.wrenches[0].force[2], -20.0);
  EXPECT_DOUBLE_EQ(decoded.wrenches[0].point_world[0], 0.4);
  EXPECT_EQ(decoded.wrenches[0].steps_left, 7);
  EXPECT_DOUBLE_EQ(decoded.tau_external[1], -1.5);
  EXPECT_TRUE(decoded.carried_torque_exceeded[1]);
  EXPECT_TRUE(decoded.carried_peak_exceeded[0]);
  EXPECT_DOUBLE_EQ(decoded.impacts[0].carried_torque_average[1], -6.0);
  EXPECT_DOUBLE_EQ(decoded.impacts[0].carried_torque_peak[1], 11.0);
  EXPECT_EQ(decoded.objects[0].name, "box");
  EXPECT_EQ(decoded.impacts[0].body2, "box");
  EXPECT_DOUBLE_EQ(decoded.impacts[0].impulse_normal, 3.5);
  EXPECT_EQ(decoded.impacts[0].joint_velocity_after[1], -0.1);
  EXPECT_TRUE(decoded.velocity_bound_exceeded[1]);
  EXPECT_TRUE(decoded.position_bound_exceeded[0]);
}

TEST(LcmTypes, CameraImageCarriesIntrinsicsAndPixels) {
  jolt_msgs::camera_image_t image{};
  image.camera_name = "cam_front";
  image.width = 4;
  image.height = 2;
  image.row_stride = 12;
  image.pixel_format = jolt_msgs::camera_image_t::FORMAT_RGB8;
  image.fx = 500;
  image.cy = 0.5;
  image.size = 24;
  image.data.assign(24, 0);
  image.data[23] = 255;
  const jolt_msgs::camera_image_t decoded = roundTrip(image);
  EXPECT_EQ(decoded.camera_name, "cam_front");
  EXPECT_EQ(decoded.data[23], 255);
  EXPECT_DOUBLE_EQ(decoded.fx, 500);
}

TEST(LcmTypes, TruncatedBufferIsRejected) {
  jolt_msgs::task_targets_t targets{};
  targets.num_targets = 1;
  targets.targets.resize(1);
  targets.targets[0].task = "ee_pose";
  targets.targets[0].num_position = 7;
  targets.targets[0].position.assign(7, 0.5);
  targets.targets[0].num_velocity = 6;
  targets.targets[0].velocity.assign(6, 0.0);
  targets.targets[0].acceleration.assign(6, 0.0);
  std::vector<uint8_t> buffer(targets.getEncodedSize());
  targets.encode(buffer.data(), 0, buffer.size());
  jolt_msgs::task_targets_t decoded;
  EXPECT_LT(decoded.decode(buffer.data(), 0, buffer.size() - 5), 0);
}

}  // namespace
