#include "robot/log_format.h"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "robot/byte_codec.h"
#include "robot/file_io.h"

namespace omnimerge {
namespace {

void PutCalibration(ByteWriter& w, const MirrorCalibration& c) {
  for (double v : {c.alpha, c.r0_m, c.focal_px, c.center_u_px, c.center_v_px,
                   c.radius_min_px, c.radius_max_px, c.heading_offset_rad}) {
    w.Put(v);
  }
}

bool GetCalibration(ByteReader& r, MirrorCalibration* c) {
  for (double* v : {&c->alpha, &c->r0_m, &c->focal_px, &c->center_u_px, &c->center_v_px,
                    &c->radius_min_px, &c->radius_max_px, &c->heading_offset_rad}) {
    if (!r.Get(v)) return false;
  }
  return true;
}

Status Truncated(const char* what) {
  return DataLoss(std::string(what) + " payload is shorter than its fields");
}

// What a record's numbers must be, for the writer (nothing else is recorded)
// and the reader (nothing else is decoded): the empty string when good, else
// why not.
std::string ContentProblem(const LogRecord& record) {
  if (const auto* s = std::get_if<LaserScan>(&record.data)) {
    return ScanContentProblem(*s);
  } else if (const auto* o = std::get_if<Odometry>(&record.data)) {
    if (!std::isfinite(o->left_m) || !std::isfinite(o->right_m) || !o->X_OB.IsFinite()) {
      return "odometry wheel distances or pose are not finite";
    }
  } else if (const auto* c = std::get_if<VelocityCommand>(&record.data)) {
    if (!std::isfinite(c->linear_mps) || !std::isfinite(c->angular_radps)) return "command is not finite";
  }
  return "";
}

Result<LaserScan> DecodeScan(ByteReader& r, Time stamp, uint32_t version) {
  LaserScan s;
  s.stamp = stamp;
  uint32_t n = 0;
  if (!r.GetPose(&s.X_BL) || !r.Get(&s.angle_min) || !r.Get(&s.angle_increment) ||
      !r.Get(&s.range_min) || !r.Get(&s.range_max) ||
      (version >= 2 && !r.Get(&s.time_increment)) || !r.Get(&n)) {
    return Truncated("scan");
  }
  if (r.remaining() != size_t{n} * sizeof(float)) {
    return DataLoss("scan says " + std::to_string(n) + " ranges but holds " +
                    std::to_string(r.remaining()) + " bytes");
  }
  s.ranges.resize(n);
  for (uint32_t i = 0; i < n; ++i) OM_CHECK(r.Get(&s.ranges[i]));
  return s;
}

Result<OmniImage> DecodeImage(ByteReader& r, Time stamp) {
  OmniImage im;
  im.stamp = stamp;
  int32_t w = 0, h = 0, c = 0;
  if (!r.GetPose(&im.X_BC) || !r.Get(&im.mirror_height_m) ||
      !GetCalibration(r, &im.calibration) || !r.Get(&w) || !r.Get(&h) || !r.Get(&c)) {
    return Truncated("image");
  }
  if (w < 0 || h < 0 || (c != 1 && c != 3) || int64_t{w} * h > (int64_t{1} << 26)) {
    return DataLoss("image has impossible size " + std::to_string(w) + "x" +
                    std::to_string(h) + "x" + std::to_string(c));
  }
  im.width = w;
  im.height = h;
  im.channels = c;
  const size_t n = static_cast<size_t>(w) * h * c;
  if (r.remaining() != n || !r.GetBytes(n, &im.pixels)) {
    return DataLoss("image pixel data is " + std::to_string(r.remaining()) +
                    " bytes, expected " + std::to_string(n));
  }
  return im;
}

}  // namespace

Time LogRecord::stamp() const {
  return std::visit([](const auto& d) { return d.stamp; }, data);
}

std::vector<uint8_t> EncodeRecordBody(const LogRecord& record) {
  ByteWriter w;
  w.Put(static_cast<uint8_t>(record.type()));
  w.Put<int64_t>(record.stamp().nanoseconds());
  w.PutString(record.sensor_id);
  if (const auto* s = std::get_if<LaserScan>(&record.data)) {
    w.PutPose(s->X_BL);
    w.Put(s->angle_min);
    w.Put(s->angle_increment);
    w.Put(s->range_min);
    w.Put(s->range_max);
    w.Put(s->time_increment);
    w.Put<uint32_t>(static_cast<uint32_t>(s->ranges.size()));
    for (float r : s->ranges) w.Put(r);
  } else if (const auto* im = std::get_if<OmniImage>(&record.data)) {
    w.PutPose(im->X_BC);
    w.Put(im->mirror_height_m);
    PutCalibration(w, im->calibration);
    w.Put<int32_t>(im->width);
    w.Put<int32_t>(im->height);
    w.Put<int32_t>(im->channels);
    w.PutBytes(im->pixels);
  } else if (const auto* o = std::get_if<Odometry>(&record.data)) {
    w.Put(o->left_m);
    w.Put(o->right_m);
    w.PutPose(o->X_OB);
  } else if (const auto* c = std::get_if<VelocityCommand>(&record.data)) {
    w.Put(c->linear_mps);
    w.Put(c->angular_radps);
  }
  return w.Take();
}

Result<LogRecord> DecodeRecordBody(std::span<const uint8_t> body, uint32_t version) {
  ByteReader r(body);
  uint8_t type = 0;
  int64_t ns = 0;
  LogRecord rec;
  if (!r.Get(&type) || !r.Get(&ns) || !r.GetString(&rec.sensor_id)) {
    return DataLoss("record header is truncated");
  }
  const Time stamp = Time::FromNanoseconds(ns);
  switch (static_cast<RecordType>(type)) {
    case RecordType::kScan: {
      OM_ASSIGN_OR_RETURN(rec.data, DecodeScan(r, stamp, version));
      break;
    }
    case RecordType::kImage: {
      OM_ASSIGN_OR_RETURN(rec.data, DecodeImage(r, stamp));
      break;
    }
    case RecordType::kOdometry: {
      Odometry o;
      o.stamp = stamp;
      if (!r.Get(&o.left_m) || !r.Get(&o.right_m) || !r.GetPose(&o.X_OB)) {
        return Truncated("odometry");
      }
      rec.data = o;
      break;
    }
    case RecordType::kCommand: {
      VelocityCommand c;
      c.stamp = stamp;
      if (!r.Get(&c.linear_mps) || !r.Get(&c.angular_radps)) return Truncated("command");
      rec.data = c;
      break;
    }
    default:
      return DataLoss("unknown record type " + std::to_string(type));
  }
  if (r.remaining() != 0) {
    return DataLoss(std::to_string(r.remaining()) + " unexpected bytes after the payload");
  }
  if (std::string why = ContentProblem(rec); !why.empty()) return DataLoss(why);
  return rec;
}

// ---------------------------------------------------------------- LogWriter

Result<LogWriter> LogWriter::Create(const std::string& path) {
  LogWriter w;
  w.path_ = path;
  w.partial_path_ = path + ".partial";
  w.out_.open(w.partial_path_, std::ios::binary | std::ios::trunc);
  if (!w.out_) return IoError("cannot create log '" + w.partial_path_ + "'");
  w.out_.write(kLogMagic, sizeof(kLogMagic));
  const uint32_t version = kLogVersion;
  w.out_.write(reinterpret_cast<const char*>(&version), sizeof(version));
  if (!w.out_) return IoError("cannot write log header to '" + w.partial_path_ + "'");
  return w;
}

LogWriter::~LogWriter() {
  if (!closed_ && out_.is_open()) (void)Close();
}

Status LogWriter::Write(const LogRecord& record) {
  if (closed_) return FailedPrecondition("log '" + path_ + "' is closed");
  if (std::string why = ContentProblem(record); !why.empty()) {
    const std::string from = record.sensor_id.empty() ? "" : " from '" + record.sensor_id + "'";
    return InvalidArgument("record" + from + " at " + std::to_string(record.stamp().seconds()) + " s: " + why +
                           "; not recorded");
  }
  const std::vector<uint8_t> body = EncodeRecordBody(record);
  const uint32_t len = static_cast<uint32_t>(body.size());
  const uint32_t crc = Crc32(body);
  out_.write(reinterpret_cast<const char*>(&len), sizeof(len));
  out_.write(reinterpret_cast<const char*>(body.data()), static_cast<std::streamsize>(len));
  out_.write(reinterpret_cast<const char*>(&crc), sizeof(crc));
  if (!out_) return IoError("cannot write record " + std::to_string(records_) + " to '" +
                            partial_path_ + "'");
  ++records_;
  return Status::Ok();
}

Status LogWriter::Close() {
  if (closed_) return Status::Ok();
  closed_ = true;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok) return IoError("cannot flush log '" + partial_path_ + "'");
  const int fd = ::open(partial_path_.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  std::filesystem::rename(partial_path_, path_, ec);
  if (ec) return IoError("cannot rename '" + partial_path_ + "' to '" + path_ + "': " + ec.message());
  return Status::Ok();
}

// ---------------------------------------------------------------- LogReader

Result<LogReader> LogReader::Open(const std::string& path) {
  LogReader r;
  r.path_ = path;
  r.in_.open(path, std::ios::binary);
  if (!r.in_) return NotFound("cannot open log '" + path + "'");
  r.in_.seekg(0, std::ios::end);
  r.file_size_ = static_cast<int64_t>(r.in_.tellg());
  r.in_.seekg(0);
  char magic[sizeof(kLogMagic)] = {};
  uint32_t version = 0;
  r.in_.read(magic, sizeof(magic));
  r.in_.read(reinterpret_cast<char*>(&version), sizeof(version));
  if (!r.in_ || std::memcmp(magic, kLogMagic, sizeof(magic)) != 0) {
    return DataLoss(path + ": not an omnimerge log (bad magic)");
  }
  if (version > kLogVersion || version == 0) {
    return DataLoss(path + ": log format version " + std::to_string(version) +
                    " is not supported (this build reads version " +
                    std::to_string(kLogVersion) + ")");
  }
  r.offset_ = sizeof(kLogMagic) + sizeof(version);
  r.version_ = version;
  return r;
}

std::string LogReader::Where() const {
  return path_ + ": record " + std::to_string(index_) + " at byte " + std::to_string(offset_);
}

Status LogReader::Seek(int64_t offset, int64_t record_index) {
  in_.clear();
  in_.seekg(offset);
  if (!in_) return IoError(path_ + ": cannot seek to byte " + std::to_string(offset));
  offset_ = offset;
  index_ = record_index;
  return Status::Ok();
}

Result<std::optional<std::vector<uint8_t>>> LogReader::ReadBody() {
  if (offset_ == file_size_) return std::optional<std::vector<uint8_t>>();
  uint32_t len = 0;
  in_.read(reinterpret_cast<char*>(&len), sizeof(len));
  if (!in_) return DataLoss(Where() + ": truncated record length");
  if (len > kMaxRecordBytes || offset_ + 8 + int64_t{len} > file_size_) {
    return DataLoss(Where() + ": record length " + std::to_string(len) +
                    " runs past the end of the file (truncated or corrupt)");
  }
  std::vector<uint8_t> body(len);
  uint32_t crc = 0;
  in_.read(reinterpret_cast<char*>(body.data()), len);
  in_.read(reinterpret_cast<char*>(&crc), sizeof(crc));
  if (!in_) return DataLoss(Where() + ": truncated record");
  if (Crc32(body) != crc) return DataLoss(Where() + ": checksum mismatch");
  return std::optional<std::vector<uint8_t>>(std::move(body));
}

Result<std::optional<LogRecord>> LogReader::Next() {
  OM_ASSIGN_OR_RETURN(std::optional<std::vector<uint8_t>> body, ReadBody());
  if (!body) return std::optional<LogRecord>();
  Result<LogRecord> rec = DecodeRecordBody(*body, version_);
  if (!rec.ok()) return rec.status().WithContext(Where());
  offset_ += 8 + static_cast<int64_t>(body->size());
  ++index_;
  return std::optional<LogRecord>(std::move(rec).value());
}

Result<std::optional<std::pair<RecordType, Time>>> LogReader::SkimNext() {
  OM_ASSIGN_OR_RETURN(std::optional<std::vector<uint8_t>> body, ReadBody());
  using Skim = std::optional<std::pair<RecordType, Time>>;
  if (!body) return Skim();
  if (body->size() < 9) return DataLoss(Where() + ": record header is truncated");
  int64_t ns = 0;
  std::memcpy(&ns, body->data() + 1, sizeof(ns));
  const auto type = static_cast<RecordType>((*body)[0]);
  offset_ += 8 + static_cast<int64_t>(body->size());
  ++index_;
  return Skim(std::make_pair(type, Time::FromNanoseconds(ns)));
}

}  // namespace omnimerge
