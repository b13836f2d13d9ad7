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

EmulatedDevice::ReplyFaults EmulatedDevice::TakeReplyFaultsLocked() {
  ReplyFaults f;
  f.corrupt = corrupt_ > 0 && corrupt_-- > 0;
  f.drop = drop_ > 0 && drop_-- > 0;
  f.garbage = garbage_ > 0 && garbage_-- > 0;
  return f;
}

void EmulatedDevice::DropAndGarbage(const ReplyFaults& f, size_t junk_min, size_t junk_spread,
                                    std::string* out) {
  if (f.drop) out->erase(rng_() % out->size(), 1);
  if (f.garbage) {
    std::string junk;
    const size_t n = junk_min + rng_() % junk_spread;
    for (size_t i = 0; i < n; ++i) junk += static_cast<char>(rng_() % 256);
    *out = junk + *out;
  }
}

void EmulatedDevice::Shutdown() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace omnimerge::hw
