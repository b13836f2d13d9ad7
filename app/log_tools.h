// Opening recorded runs of either format behind the Robot interface.
#pragma once

#include <memory>
#include <string>

#include "nav/slam/trajectory.h"
#include "robot/robot_interface.h"

namespace omnimerge::app {

// An omnimerge log (by its magic) or else a CARMEN text log, as a Robot.
Result<std::unique_ptr<Robot>> OpenRecordedRun(const std::string& path);
// Converts a CARMEN log into an omnimerge log; returns records written.
// Problems with single lines are logged as warnings and skipped.
Result<int64_t> ImportCarmen(const std::string& carmen_path, const std::string& log_path);
// Spins `robot` to its end, showing progress on a terminal.
Status ReplayAll(Robot& robot, SensorSink& sink);
// A reference trajectory: an omnimerge trajectory file (docs/slam.md,
// "Formats"), another tool's ground truth ("stamp x y theta" or TUM "stamp
// x y z qx qy qz qw" lines: nav::ParsePlainTrajectory), or else a CARMEN
// log, whose laser lines' odometry poses are
// taken (a corrected log's poses; its ODOM lines are not, corrected logs
// write them as zeros). Sorted by stamp. Errors name the file.
Result<std::vector<nav::TimedPose>> ReadReferenceTrajectory(const std::string& path);

}  // namespace omnimerge::app
