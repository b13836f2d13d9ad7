#include "hw/pty_device.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include "hw/serial_port.h"

namespace omnimerge::hw {

PtyDevice::~PtyDevice() {
  ClosePty();
  if (!link_.empty()) ::unlink(link_.c_str());
}

Result<std::unique_ptr<PtyDevice>> PtyDevice::Create(const std::string& link, uint64_t seed) {
  std::unique_ptr<PtyDevice> d(new PtyDevice());
  d->link_ = link;
  d->rng_.seed(seed);
  OM_RETURN_IF_ERROR(d->OpenPty());
  return d;
}

Status PtyDevice::OpenPty() {
  char name[256] = {0};
  if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0) {
    return Unavailable(std::string("openpty failed: ") + std::strerror(errno));
  }
  slave_name_ = name;
  termios t{};
  tcgetattr(slave_, &t);
  cfmakeraw(&t);
  cfsetispeed(&t, B9600);
  cfsetospeed(&t, B9600);
  tcsetattr(slave_, TCSANOW, &t);
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  fcntl(master_, F_SETFD, FD_CLOEXEC);
  fcntl(slave_, F_SETFD, FD_CLOEXEC);
  if (!link_.empty()) {
    const std::string tmp = link_ + ".new";
    ::unlink(tmp.c_str());
    if (::symlink(slave_name_.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), link_.c_str()) != 0) {
      return Unavailable("cannot link '" + link_ + "' to " + slave_name_ + ": " + std::strerror(errno));
    }
  }
  return Status::Ok();
}

void PtyDevice::ClosePty() {
  if (master_ >= 0) ::close(master_);
  if (slave_ >= 0) ::close(slave_);
  master_ = slave_ = -1;
}

std::string PtyDevice::path() const { return link_.empty() ? slave_name_ : link_; }

int PtyDevice::driver_baud() const { return slave_ >= 0 ? CurrentBaud(slave_) : 0; }

std::string PtyDevice::Read(Duration timeout) {
  if (master_ < 0) {
    std::this_thread::sleep_for(std::chrono::nanoseconds(timeout.nanoseconds()));
    return "";
  }
  pollfd p{master_, POLLIN, 0};
  const int ms = static_cast<int>(std::max<int64_t>(0, timeout.nanoseconds() / 1000000));
  if (::poll(&p, 1, ms) <= 0) return "";
  char buf[1024];
  const ssize_t n = ::read(master_, buf, sizeof buf);
  return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
}

void PtyDevice::Write(std::string_view bytes) {
  if (master_ < 0) return;
  // Gives up when no byte could be written for 200 ms (nobody reading).
  auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  size_t done = 0;
  while (done < bytes.size() && std::chrono::steady_clock::now() < deadline) {
    size_t chunk = bytes.size() - done;
    if (split_writes_) {
      chunk = std::min<size_t>(chunk, 1 + rng_() % 7);
      if (done > 0) std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
    const ssize_t n = ::write(master_, bytes.data() + done, chunk);
    if (n > 0) {
      done += static_cast<size_t>(n);
      deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
    } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
      return;
    } else {
      pollfd p{master_, POLLOUT, 0};
      ::poll(&p, 1, 10);
    }
  }
}

Status PtyDevice::Replug(Duration unplugged) {
  ClosePty();
  std::this_thread::sleep_for(std::chrono::nanoseconds(unplugged.nanoseconds()));
  return OpenPty();
}

}  // namespace omnimerge::hw
