#include "hw/emulated_device.h"

namespace omnimerge::hw {

void EmulatedDevice::CorruptChecksums(int n) { std::lock_guard<std::mutex> l(mu_); corrupt_ += n; }
void EmulatedDevice::DropBytes(int n) { std::lock_guard<std::mutex> l(mu_); drop_ += n; }
void EmulatedDevice::InjectGarbage(int n) { std::lock_guard<std::mutex> l(mu_); garbage_ += n; }
void EmulatedDevice::SetSplitWrites(bool on) { std::lock_guard<std::mutex> l(mu_); pty_->set_split_writes(on); }

void EmulatedDevice::Stall(Duration d) {
  std::lock_guard<std::mutex> l(mu_);
  stall_until_ = std::chrono::steady_clock::now() + std::chrono::nanoseconds(d.nanoseconds());
}

void EmulatedDevice::Disconnect(Duration unplugged) {
  std::lock_guard<std::mutex> l(mu_);
  replug_ = unplugged;
  replug_pending_ = true;
}

void EmulatedDevice::Shutdown() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace omnimerge::hw
