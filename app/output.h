// Writing results: JSON and PNG files go through WriteFileAtomically, so a
// crash never leaves a half-written result.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <string>

#include "robot/status.h"

namespace omnimerge::app {

Status WriteJsonFile(const std::string& path, const nlohmann::json& json);
Status WritePngFile(const std::string& path, const cv::Mat& image);
// Creates `dir` (and parents) when missing.
Status EnsureDirectory(const std::string& dir);
// Folder of the shared real data (../shared/data next to the source tree),
// overridable with the OMNIMERGE_DATA environment variable.
std::string SharedDataDir();

}  // namespace omnimerge::app
