#include "config/yaml_loader.h"

#include <gtest/gtest.h>

#include "robot/robot_description.h"

namespace omnimerge::config {
namespace {

Status Load(const std::string& yaml) {
  return LoadYamlString<RobotDescription>(yaml, "robot.yaml").status();
}

void ExpectError(const std::string& yaml, const std::string& where, const std::string& what) {
  const Status s = Load(yaml);
  ASSERT_FALSE(s.ok()) << yaml;
  EXPECT_EQ(s.message().rfind(where, 0), 0u) << "message: " << s.message();
  EXPECT_NE(s.message().find(what), std::string::npos) << "message: " << s.message();
}

TEST(YamlLoader, ReadsFieldsAndKeepsDefaults) {
  auto d = LoadYamlString<RobotDescription>(
      "name: scout\n"
      "base:\n"
      "  wheel_base: 0.30\n"
      "sensors:\n"
      "  - {id: front, kind: laser, pose: [0.2, 0, 0], height: 0.3}\n",
      "robot.yaml");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->name, "scout");
  EXPECT_DOUBLE_EQ(d->base.wheel_base_m, 0.30);
  EXPECT_DOUBLE_EQ(d->base.length_m, BaseSpec{}.length_m);  // default kept
  ASSERT_EQ(d->sensors.size(), 1u);
  EXPECT_DOUBLE_EQ(d->sensors[0].X_BS.x, 0.2);
}

TEST(YamlLoader, EmptyDocumentGivesValidatedDefaults) {
  auto d = LoadYamlString<RobotDescription>("", "robot.yaml");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->sensors.size(), 3u);
}

TEST(YamlLoader, RejectsUnknownKeyWithLine) {
  ExpectError("name: scout\nbase:\n  wheel_bas: 0.3\n", "robot.yaml:3:", "unknown key 'base.wheel_bas'");
}

TEST(YamlLoader, RejectsWrongTypesWithLine) {
  ExpectError("name: x\nbase:\n  length: long\n", "robot.yaml:3:", "base.length: expected a number, got 'long'");
  ExpectError("base: [1, 2]\n", "robot.yaml:1:", "base: expected a mapping");
  ExpectError("name: [a, b]\n", "robot.yaml:1:", "name: expected a string, got a list");
  ExpectError("sensors:\n  - {id: a, kind: laser, pose: [0, 0]}\n", "robot.yaml:2:",
              "sensors[0].pose: expected a list of 3 numbers");
  ExpectError("base:\n  width: .nan\n", "robot.yaml:2:", "expected a finite number");
}

TEST(YamlLoader, RejectsMalformedYamlWithLine) {
  ExpectError("name: x\nbase: {length: 1\nsensors: []\n", "robot.yaml:", "malformed YAML");
}

TEST(YamlLoader, ValidateFailuresCarryTheStructsLine) {
  ExpectError("name: x\nsensors:\n  - {id: a, kind: laser}\n  - {id: b, kind: sonar}\n",
              "robot.yaml:4:", "kind must be 'laser' or 'camera'");
  ExpectError("name: x\nbase:\n  wheel_base: -1\n", "robot.yaml:3:", "wheel_base must be a positive number");
  // Whole-struct rule (unique ids) reported at the document.
  ExpectError("sensors:\n  - {id: a, kind: laser}\n  - {id: a, kind: camera}\n", "robot.yaml",
              "sensor id 'a' is used twice");
}

}  // namespace
}  // namespace omnimerge::config
