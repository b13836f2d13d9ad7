// A scratch file for fuzz targets whose parser reads a path: the input bytes
// are written to one file per process under /dev/shm (or TMPDIR) for as long
// as the ScratchFile lives (a crash mid-parse leaves it behind; libFuzzer
// keeps the input anyway).
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace omnimerge::fuzz {

class ScratchFile {
 public:
  explicit ScratchFile(std::string_view bytes) : path_(Path()) {
    FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f) return;
    ok_ = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    ok_ = std::fclose(f) == 0 && ok_;
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  bool ok() const { return ok_; }  // false: the input could not be written (skip it)
  const std::string& path() const { return path_; }

 private:
  static std::string Path() {
    const char* dir = std::getenv("TMPDIR");
    const std::string d = dir ? dir : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
    return d + "/omnimerge-fuzz-" + std::to_string(getpid());
  }
  std::string path_;
  bool ok_ = false;
};

}  // namespace omnimerge::fuzz
