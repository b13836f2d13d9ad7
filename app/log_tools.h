// Opening recorded runs of either format behind the Robot interface.
#pragma once

#include <memory>
#include <string>

#include "robot/robot_interface.h"

namespace omnimerge::app {

// An omnimerge log (by its magic) or else a CARMEN text log, as a Robot.
Result<std::unique_ptr<Robot>> OpenRecordedRun(const std::string& path);
// Converts a CARMEN log into an omnimerge log; returns records written.
// Problems with single lines are logged as warnings and skipped.
Result<int64_t> ImportCarmen(const std::string& carmen_path, const std::string& log_path);
// Spins `robot` to its end, showing progress on a terminal.
Status ReplayAll(Robot& robot, SensorSink& sink);

}  // namespace omnimerge::app
