#include "hw/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace omnimerge::hw {
namespace {

int TimeoutMs(Duration d) {
  const int64_t ms = (d.nanoseconds() + 999999) / 1000000;
  return ms <= 0 ? 0 : static_cast<int>(ms > 1000000 ? 1000000 : ms);
}

std::string Errno() { return std::strerror(errno); }

}  // namespace

Time WallTime() {
  return Time::FromNanoseconds(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

unsigned BaudConstant(int baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    default: return 0;
  }
}

int CurrentBaud(int fd) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) return 0;
  const speed_t s = cfgetospeed(&t);
  for (int b : {1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000,
                921600}) {
    if (BaudConstant(b) == s) return b;
  }
  return 0;
}

SerialPort::~SerialPort() { Close(); }

SerialPort::SerialPort(SerialPort&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) {
  other.fd_ = -1;
}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

Result<SerialPort> SerialPort::Open(const std::string& path, int baud) {
  if (BaudConstant(baud) == 0) {
    return InvalidArgument("serial port '" + path + "': unsupported baud rate " +
                           std::to_string(baud));
  }
  SerialPort port;
  port.path_ = path;
  port.fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (port.fd_ < 0) return Unavailable("cannot open serial port '" + path + "': " + Errno());
  if (!isatty(port.fd_)) return InvalidArgument("'" + path + "' is not a serial port (tty)");
  if (ioctl(port.fd_, TIOCEXCL) != 0) {
    return Unavailable("serial port '" + path + "': cannot take it exclusively: " + Errno());
  }
  termios t{};
  if (tcgetattr(port.fd_, &t) != 0) {
    return Unavailable("serial port '" + path + "': tcgetattr: " + Errno());
  }
  cfmakeraw(&t);                         // no echo, no canonical mode, no translation, 8 bits
  t.c_cflag &= ~(PARENB | CSTOPB | CSIZE | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;     // 8N1, ignore modem lines
  t.c_iflag &= ~(IXON | IXOFF | IXANY);  // no software flow control
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (tcsetattr(port.fd_, TCSANOW, &t) != 0) {
    return Unavailable("serial port '" + path + "': tcsetattr: " + Errno());
  }
  OM_RETURN_IF_ERROR(port.SetBaud(baud));
  port.Flush();
  return port;
}

Status SerialPort::SetBaud(int baud) {
  const speed_t s = BaudConstant(baud);
  if (s == 0) return InvalidArgument("serial port '" + path_ + "': unsupported baud rate " + std::to_string(baud));
  termios t{};
  if (tcgetattr(fd_, &t) != 0) return Unavailable("serial port '" + path_ + "': tcgetattr: " + Errno());
  cfsetispeed(&t, s);
  cfsetospeed(&t, s);
  if (tcsetattr(fd_, TCSANOW, &t) != 0) {
    return Unavailable("serial port '" + path_ + "': cannot set " + std::to_string(baud) + " baud: " + Errno());
  }
  return Status::Ok();
}

void SerialPort::Flush() {
  if (fd_ >= 0) tcflush(fd_, TCIOFLUSH);
}

Status SerialPort::Write(std::string_view data, Duration timeout) {
  if (fd_ < 0) return Unavailable("serial port '" + path_ + "' is closed");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(timeout.nanoseconds());
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      return Unavailable("serial port '" + path_ + "': write: " + Errno());
    }
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) {
      return Unavailable("serial port '" + path_ + "': write timed out");
    }
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, TimeoutMs(Duration::FromNanoseconds(std::chrono::nanoseconds(left).count())));
    if (p.revents & (POLLHUP | POLLERR)) return Unavailable("serial port '" + path_ + "': device hung up");
  }
  return Status::Ok();
}

Result<std::string> SerialPort::Read(size_t max, Duration timeout) {
  if (fd_ < 0) return Unavailable("serial port '" + path_ + "' is closed");
  pollfd p{fd_, POLLIN, 0};
  int r;
  do {
    r = ::poll(&p, 1, TimeoutMs(timeout));
  } while (r < 0 && errno == EINTR);
  if (r < 0) return Unavailable("serial port '" + path_ + "': poll: " + Errno());
  if (r == 0) return std::string();
  std::string out(max, '\0');
  const ssize_t n = ::read(fd_, out.data(), max);
  if (n > 0) {
    out.resize(static_cast<size_t>(n));
    return out;
  }
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return std::string();
  if (p.revents & (POLLHUP | POLLERR) || n == 0 || errno == EIO) {
    return Unavailable("serial port '" + path_ + "': device hung up (unplugged?)");
  }
  return Unavailable("serial port '" + path_ + "': read: " + Errno());
}

void SerialPort::Close() {
  if (fd_ >= 0) {
    ioctl(fd_, TIOCNXCL);
    ::close(fd_);
    fd_ = -1;
  }
}

}  // namespace omnimerge::hw
