#include "hw/p2os_emulator.h"

#include "hw/serial_port.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omnimerge::hw {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kRadPerUnit = 2.0 * std::numbers::pi / 4096.0;

uint16_t Mod(long v, long m) { return static_cast<uint16_t>(((v % m) + m) % m); }

double Approach(double value, double target, double max_step) {
  return value + std::clamp(target - value, -max_step, max_step);
}

}  // namespace

Result<std::unique_ptr<P2osEmulator>> P2osEmulator::Start(P2osEmulatorOptions options) {
  if (BaudConstant(options.baud) == 0) return InvalidArgument("P2OS emulator: unsupported baud " + std::to_string(options.baud));
  if (!(options.sip_period_s > 0) || !(options.wheel_base_m > 0)) {
    return InvalidArgument("P2OS emulator: sip_period and wheel_base must be positive");
  }
  OM_ASSIGN_OR_RETURN(std::unique_ptr<PtyDevice> pty, PtyDevice::Create(options.link, options.seed));
  std::unique_ptr<P2osEmulator> e(new P2osEmulator(std::move(options), std::move(pty)));
  e->thread_ = std::thread([p = e.get()] { p->Run(); });
  return e;
}

P2osEmulator::P2osEmulator(P2osEmulatorOptions options, std::unique_ptr<PtyDevice> pty)
    : EmulatedDevice(std::move(pty), options.seed), options_(std::move(options)),
      max_v_(options_.max_linear_mps), max_w_(options_.max_angular_radps),
      acc_v_(options_.linear_accel_mps2), acc_w_(options_.angular_accel_radps2) {}

P2osEmulator::~P2osEmulator() { Shutdown(); }

void P2osEmulator::SetStall(bool left, bool right) {
  std::lock_guard<std::mutex> l(mu_);
  stall_left_ = left;
  stall_right_ = right;
}
std::vector<SentSip> P2osEmulator::sent() const { std::lock_guard<std::mutex> l(mu_); return sent_; }
double P2osEmulator::linear_mps() const { std::lock_guard<std::mutex> l(mu_); return v_; }
double P2osEmulator::angular_radps() const { std::lock_guard<std::mutex> l(mu_); return w_; }

void P2osEmulator::Handle(const std::vector<uint8_t>& payload) {
  Result<p2os::ClientCommand> r = p2os::ParseCommand(payload);
  if (!r.ok()) return;
  const p2os::ClientCommand& c = *r;
  const bool bare = payload.size() == 1;
  if (!open_) {
    if (c.command == p2os::kSync0 && bare) {
      pty_->Write(p2os::CommandPacket(p2os::kSync0));
      sync_ = 1;
    } else if (c.command == p2os::kSync1 && bare && sync_ == 1) {
      pty_->Write(p2os::CommandPacket(p2os::kSync1));
      sync_ = 2;
    } else if (c.command == p2os::kSync2 && bare && sync_ == 2) {
      static const char kId[] = "\x02omnimerge-emulator\0Pioneer\0P3DX-SH";
      pty_->Write(p2os::Frame(std::span(reinterpret_cast<const uint8_t*>(kId), sizeof kId)));
      sync_ = 3;
    } else if (c.command == p2os::kOpen && bare && sync_ == 3) {
      open_ = true;
      enabled_ = false;
      std::lock_guard<std::mutex> l(mu_);
      X_WS_ = X_WB_;  // OPEN resets the reported pose
    }
    return;
  }
  std::lock_guard<std::mutex> l(mu_);
  const double arg = c.argument;
  switch (c.command) {
    case p2os::kPulse: ++pulses_; break;
    case p2os::kClose: open_ = false; sync_ = 0; v_cmd_ = w_cmd_ = 0; break;
    case p2os::kEnable: enabled_ = c.argument != 0; break;
    case p2os::kVel: v_cmd_ = arg * 1e-3; break;
    case p2os::kRvel: w_cmd_ = arg * std::numbers::pi / 180.0; break;
    case p2os::kVel2:
      if (payload.size() >= 4) {
        const double right = static_cast<int8_t>(payload[2]) * 0.02, left = static_cast<int8_t>(payload[3]) * 0.02;
        v_cmd_ = 0.5 * (left + right);
        w_cmd_ = (right - left) / options_.wheel_base_m;
      }
      break;
    case p2os::kStop: v_cmd_ = w_cmd_ = 0; ++stops_; break;
    case p2os::kEStop: v_ = w_ = v_cmd_ = w_cmd_ = 0; ++estops_; break;
    case p2os::kSetV: if (arg > 0) max_v_ = std::min(arg * 1e-3, options_.max_linear_mps); break;
    case p2os::kSetRv: if (arg > 0) max_w_ = std::min(arg * std::numbers::pi / 180.0, options_.max_angular_radps); break;
    case p2os::kSetA: if (arg > 0) acc_v_ = arg * 1e-3; break;
    case p2os::kSetRa: if (arg > 0) acc_w_ = arg * std::numbers::pi / 180.0; break;
    default: break;
  }
}

void P2osEmulator::Step(double dt) {
  std::lock_guard<std::mutex> l(mu_);
  const bool drive = open_ && enabled_;
  const double vt = drive ? std::clamp(v_cmd_, -max_v_, max_v_) : 0.0;
  const double wt = drive ? std::clamp(w_cmd_, -max_w_, max_w_) : 0.0;
  v_ = Approach(v_, vt, acc_v_ * dt);
  w_ = Approach(w_, wt, acc_w_ * dt);
  // Exact arc over dt at constant (v, w).
  const double dth = w_ * dt, ds = v_ * dt;
  const double chord = std::fabs(dth) < 1e-12 ? ds : 2.0 * v_ / w_ * std::sin(0.5 * dth);
  X_WB_ = X_WB_ * Pose2{chord * std::cos(0.5 * dth), chord * std::sin(0.5 * dth), NormalizeAngle(dth)};
  left_m_ += ds - 0.5 * dth * options_.wheel_base_m;
  right_m_ += ds + 0.5 * dth * options_.wheel_base_m;
}

void P2osEmulator::SendSip() {
  SentSip s;
  ReplyFaults faults;
  {
    std::lock_guard<std::mutex> l(mu_);
    const Pose2 X_SB = X_WS_.Inverse() * X_WB_;
    s.X_WB = X_WB_;
    s.X_SB = X_SB;
    s.left_m = left_m_;
    s.right_m = right_m_;
    p2os::Sip& p = s.sip;
    p.moving = v_ != 0 || w_ != 0;
    p.x_raw = Mod(std::lround(X_SB.x * 1000.0), 32768);
    p.y_raw = Mod(std::lround(X_SB.y * 1000.0), 32768);
    p.th_raw = Mod(std::lround(X_SB.theta / kRadPerUnit), 4096);
    p.left_mmps = static_cast<int16_t>(std::lround((v_ - 0.5 * w_ * options_.wheel_base_m) * 1000.0));
    p.right_mmps = static_cast<int16_t>(std::lround((v_ + 0.5 * w_ * options_.wheel_base_m) * 1000.0));
    p.battery_dv = static_cast<uint8_t>(std::clamp(std::lround(options_.battery_v * 10.0), 0L, 255L));
    p.stall_bumpers = static_cast<uint16_t>((stall_left_ ? 0x0001 : 0) | (stall_right_ ? 0x0100 : 0));
    p.flags = enabled_ ? 0x0001 : 0;
    p.has_extension = true;
    p.battery_x10 = static_cast<uint16_t>(std::lround(options_.battery_v * 10.0));
    p.rotvel_ddps = static_cast<int16_t>(std::lround(w_ * 1800.0 / std::numbers::pi));
    faults = TakeReplyFaultsLocked();
  }
  std::string out = p2os::Frame(p2os::EncodeSip(s.sip));
  if (faults.corrupt) out[out.size() - 1 - rng_() % 2] ^= static_cast<char>(1 + rng_() % 255);
  DropAndGarbage(faults, 3, 40, &out);
  s.faulty = faults.any();
  {
    std::lock_guard<std::mutex> l(mu_);
    sent_.push_back(s);
  }
  pty_->Write(out);
}

void P2osEmulator::Run() {
  auto last = Clock::now();
  auto next_sip = last;
  last_packet_ = last;
  bool tripped = false;
  const auto period = std::chrono::nanoseconds(static_cast<int64_t>(options_.sip_period_s * 1e9));
  while (!stop_) {
    bool replug;
    Duration replug_time;
    Clock::time_point stall;
    {
      std::lock_guard<std::mutex> l(mu_);
      replug = replug_pending_;
      replug_pending_ = false;
      replug_time = replug_;
      stall = stall_until_;
    }
    if (replug) {  // the cable: the robot keeps its state, the link goes down
      (void)pty_->Replug(replug_time);
      open_ = false;
      sync_ = 0;
      reader_.Clear();
    }
    if (Clock::now() >= stall) {
      const std::string bytes = pty_->Read(Duration::FromMilliseconds(2));
      if (!bytes.empty()) {
        if (pty_->driver_baud() != options_.baud) {
          // Wrong baud rate: the robot sees framing errors and answers noise.
          std::string noise;
          for (size_t i = 0; i < bytes.size() / 2 + 1; ++i) noise += static_cast<char>(rng_() % 256);
          pty_->Write(noise);
        } else {
          reader_.Append(bytes);
          while (auto p = reader_.Next()) {
            last_packet_ = Clock::now();
            tripped = false;
            Handle(*p);
          }
        }
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    const auto now = Clock::now();
    Step(std::chrono::duration<double>(now - last).count());
    last = now;
    if (open_ && !tripped && now - last_packet_ > std::chrono::duration<double>(options_.watchdog_s)) {
      std::lock_guard<std::mutex> l(mu_);
      v_cmd_ = w_cmd_ = 0;  // firmware watchdog
      tripped = true;
      ++watchdog_trips_;
    }
    if (!open_) next_sip = now + period;
    if (open_ && now >= next_sip && now >= stall) {
      SendSip();
      next_sip += period;
      if (next_sip < now) next_sip = now + period;
    }
  }
}

}  // namespace omnimerge::hw
