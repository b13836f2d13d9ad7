#include "app/output.h"

#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "robot/file_io.h"

namespace omnimerge::app {

Status WriteJsonFile(const std::string& path, const nlohmann::json& json) {
  return WriteFileAtomically(path, json.dump(2) + "\n");
}

Status WritePngFile(const std::string& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) {
    return Internal("cannot encode PNG for '" + path + "'");
  }
  return WriteFileAtomically(path, bytes);
}

Status EnsureDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return IoError("cannot create folder '" + dir + "': " + ec.message());
  return Status::Ok();
}

std::string SharedDataDir() {
  if (const char* env = std::getenv("OMNIMERGE_DATA"); env && *env) return env;
  return std::string(OMNIMERGE_SHARED_DIR) + "/data";
}

}  // namespace omnimerge::app
