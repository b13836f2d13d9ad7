// Small, careful file helpers shared by every layer that persists data.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "robot/status.h"

struct gzFile_s;  // zlib's (zlib.h), kept out of this header

namespace omnimerge {

// CRC-32 (IEEE 802.3, reflected: zlib's crc32). `crc` chains calls.
uint32_t Crc32(std::span<const uint8_t> bytes, uint32_t crc = 0);

// Writes `bytes` to `path` atomically: a temporary file in the same folder,
// fsync, rename over `path`, fsync of the folder. Readers see the old file or
// the new one, never a mix.
Status WriteFileAtomically(const std::string& path, std::span<const uint8_t> bytes);
Status WriteFileAtomically(const std::string& path, const std::string& text);

// Whole-file read; a clear error naming the path when it fails.
Result<std::vector<uint8_t>> ReadFileBytes(const std::string& path);

// A text file read line by line, plain or gzip-compressed: Radish logs and
// the corrected benchmark logs come as .gz, and need not be unpacked first.
// zlib tells the two apart by the gzip magic; a plain file is read as is.
class TextLines {
 public:
  // Errors: NotFound naming the path.
  static Result<TextLines> Open(const std::string& path);
  // The next line, without its '\n'. False at the end of the file, or when
  // the read failed: then status() says why.
  bool Next(std::string* line);
  // Ok, or DataLoss naming the path and the line reached: a gzip stream that
  // is corrupt or ends early (a truncated download), a read error.
  const Status& status() const { return status_; }
  bool compressed() const { return compressed_; }
  int64_t line_number() const { return line_number_; }  // of the line Next() gave last

 private:
  struct Closer {
    void operator()(::gzFile_s* f) const;
  };
  TextLines(::gzFile_s* f, std::string path);
  std::unique_ptr<::gzFile_s, Closer> file_;
  std::string path_;
  Status status_;
  bool compressed_ = false;
  int64_t line_number_ = 0;
};

// The whole text of a file, plain or gzip-compressed (TextLines).
Result<std::string> ReadTextFile(const std::string& path);

}  // namespace omnimerge
