// The omnimerge run log, version 2: a recorded stream of measurements and
// commands (docs/log-format.md is the reference; keep both in step).
//
//   file    := magic "OMNILOG\n" (8 bytes) | u32 version | record*
//   record  := u32 body_length | body | u32 crc32(body)
//   body    := u8 type | i64 stamp_ns | str sensor_id | payload(type)
//
// Little-endian throughout; str = u16 length + bytes; f32/f64 IEEE-754.
// Readers reject a wrong magic, a newer version, a bad checksum, a truncated
// record or a NaN range, naming the file, record index and byte offset.
#pragma once

#include <cstdint>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "robot/measurements.h"
#include "robot/status.h"

namespace omnimerge {

inline constexpr char kLogMagic[8] = {'O', 'M', 'N', 'I', 'L', 'O', 'G', '\n'};
inline constexpr uint32_t kLogVersion = 2;  // 2: scans carry time_increment (1: read as 0)
inline constexpr uint32_t kMaxRecordBytes = 64u << 20;  // bytes; larger is corruption

enum class RecordType : uint8_t { kScan = 1, kImage = 2, kOdometry = 3, kCommand = 4 };

struct LogRecord {
  std::string sensor_id;  // "" for odometry and commands
  std::variant<LaserScan, OmniImage, Odometry, VelocityCommand> data;

  RecordType type() const { return static_cast<RecordType>(data.index() + 1); }
  Time stamp() const;
  bool operator==(const LogRecord&) const = default;
};

// Body bytes of one record (type, stamp, id, payload), without framing.
std::vector<uint8_t> EncodeRecordBody(const LogRecord& record);
// Inverse of EncodeRecordBody for a file of format `version` (1 or 2);
// rejects malformed or out-of-range content (NaN or infinite numbers where
// the writer refuses them: docs/log-format.md).
Result<LogRecord> DecodeRecordBody(std::span<const uint8_t> body, uint32_t version = kLogVersion);

// Appends records to `path + ".partial"` and renames it to `path` on Close(),
// so a crash leaves a readable partial log and never a half-written final one.
class LogWriter {
 public:
  static Result<LogWriter> Create(const std::string& path);
  LogWriter(LogWriter&&) = default;
  LogWriter& operator=(LogWriter&&) = default;
  ~LogWriter();

  Status Write(const LogRecord& record);
  Status Close();  // flush, fsync, rename; idempotent
  int64_t records_written() const { return records_; }

 private:
  LogWriter() = default;
  std::string path_;
  std::string partial_path_;
  std::ofstream out_;
  int64_t records_ = 0;
  bool closed_ = false;
};

// Reads records in file order.
class LogReader {
 public:
  static Result<LogReader> Open(const std::string& path);
  // The next record, std::nullopt at a clean end of file, or an error naming
  // the record index and byte offset.
  Result<std::optional<LogRecord>> Next();
  // Byte offset of the next record; Seek() returns to one (used by replay).
  int64_t Tell() const { return offset_; }
  Status Seek(int64_t offset, int64_t record_index);
  // Reads only the type and stamp of the next record and skips its payload.
  Result<std::optional<std::pair<RecordType, Time>>> SkimNext();
  const std::string& path() const { return path_; }
  uint32_t version() const { return version_; }  // the file's format version

 private:
  LogReader() = default;
  Result<std::optional<std::vector<uint8_t>>> ReadBody();
  std::string Where() const;

  std::string path_;
  std::ifstream in_;
  int64_t offset_ = 0;   // bytes
  int64_t index_ = 0;    // record number, from 0
  int64_t file_size_ = 0;
  uint32_t version_ = kLogVersion;  // of the file being read
};

}  // namespace omnimerge
