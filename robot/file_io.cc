#include "robot/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace omnimerge {
namespace {

std::string Errno(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

}  // namespace

uint32_t Crc32(std::span<const uint8_t> bytes, uint32_t crc) {
  // zlib's crc32 takes a uInt length: long spans in pieces.
  uLong c = crc;
  for (size_t done = 0; done < bytes.size();) {
    const size_t n = std::min<size_t>(bytes.size() - done, 1u << 30);
    c = crc32(c, bytes.data() + done, static_cast<uInt>(n));
    done += n;
  }
  return static_cast<uint32_t>(c);
}

Status WriteFileAtomically(const std::string& path, std::span<const uint8_t> bytes) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  fs::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  std::string tmpl = (dir / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) return IoError(Errno("cannot create a temporary file next to", path));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      Status s = IoError(Errno("cannot write", tmpl));
      ::close(fd);
      ::unlink(tmpl.c_str());
      return s;
    }
    done += static_cast<size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0) {
    Status s = IoError(Errno("cannot flush", tmpl));
    ::close(fd);
    ::unlink(tmpl.c_str());
    return s;
  }
  ::close(fd);
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    Status s = IoError(Errno("cannot rename a temporary file onto", path));
    ::unlink(tmpl.c_str());
    return s;
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& text) {
  return WriteFileAtomically(
      path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

Result<std::vector<uint8_t>> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound(Errno("cannot open", path));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  if (in.bad()) return IoError(Errno("cannot read", path));
  return bytes;
}

void TextLines::Closer::operator()(gzFile_s* f) const { gzclose(f); }

TextLines::TextLines(gzFile_s* f, std::string path) : file_(f), path_(std::move(path)) {
  compressed_ = gzdirect(f) == 0;
}

Result<TextLines> TextLines::Open(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return NotFound("cannot open '" + path + "': no such file");
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) return NotFound(Errno("cannot open", path));
  gzbuffer(f, 1 << 17);
  return TextLines(f, path);
}

bool TextLines::Next(std::string* line) {
  line->clear();
  if (!status_.ok() || !file_) return false;
  char buf[1 << 14];
  bool got = false;
  while (gzgets(file_.get(), buf, sizeof(buf))) {
    got = true;
    const size_t n = std::strlen(buf);
    if (n > 0 && buf[n - 1] == '\n') {
      line->append(buf, n - 1);
      ++line_number_;
      return true;
    }
    line->append(buf, n);
  }
  int err = Z_OK;
  std::string why = gzerror(file_.get(), &err);
  if (err != Z_OK) {
    if (err == Z_ERRNO) why = std::strerror(errno);
    if (why.rfind(path_ + ": ", 0) == 0) why.erase(0, path_.size() + 2);  // zlib names the file too
    status_ = DataLoss(path_ + ":" + std::to_string(line_number_ + 1) + ": " + why +
                       (compressed_ ? " (gzip stream corrupt or cut short)" : ""));
    return false;
  }
  if (got) ++line_number_;  // a last line without '\n'
  return got;
}

Result<std::string> ReadTextFile(const std::string& path) {
  OM_ASSIGN_OR_RETURN(TextLines lines, TextLines::Open(path));
  std::string text, line;
  while (lines.Next(&line)) {
    text += line;
    text += '\n';
  }
  OM_RETURN_IF_ERROR(lines.status());
  return text;
}

}  // namespace omnimerge
