#include "hw/p2os_driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "robot/differential_drive.h"

namespace omnimerge::hw {
namespace {

constexpr double kRadPerUnit = 2.0 * std::numbers::pi / 4096.0;  // THPOS unit

int64_t Wrap(int64_t diff, int64_t modulus) {  // signed difference modulo `modulus`
  diff %= modulus;
  if (diff >= modulus / 2) diff -= modulus;
  if (diff < -modulus / 2) diff += modulus;
  return diff;
}

void Sleep(const std::atomic<bool>& stop, double s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
  while (!stop && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}


}  // namespace

Status P2osOptions::Validate() const {
  if (port.empty()) return InvalidArgument("base port is empty");
  if (bauds.empty()) return InvalidArgument("base bauds is empty");
  for (int b : bauds) {
    if (BaudConstant(b) == 0) return InvalidArgument("base baud " + std::to_string(b) + " is not a standard rate");
  }
  if (!(max_linear_mps > 0) || !(max_angular_radps > 0)) return InvalidArgument("base limits must be positive");
  if (!(wheel_base_m > 0)) return InvalidArgument("base wheel_base must be positive");
  if (command_mode != "vel_rvel" && command_mode != "vel2") {
    return InvalidArgument("base command_mode must be 'vel_rvel' or 'vel2', got '" + command_mode + "'");
  }
  if (!(pulse_period_s > 0) || !(watchdog_s > 0) || !(reply_timeout_s > 0) || !(sip_timeout_s > 0) ||
      !(reconnect_period_s > 0)) {
    return InvalidArgument("base periods and timeouts must be positive");
  }
  return Status::Ok();
}

P2osDriver::P2osDriver(P2osOptions options, std::function<Time()> clock)
    : options_(std::move(options)), clock_(std::move(clock)) {}

Status P2osDriver::Send(const std::string& packet) {
  return port_.Write(packet, Duration::FromSeconds(options_.reply_timeout_s));
}

void P2osDriver::SyncStats() {
  stats_.bad_checksums = reader_.bad_checksums();
  stats_.skipped_bytes = reader_.skipped_bytes();
}

Result<std::optional<std::vector<uint8_t>>> P2osDriver::NextPacket(Duration timeout) {
  const Time deadline = clock_() + timeout;
  while (true) {
    std::optional<std::vector<uint8_t>> p = reader_.Next();
    SyncStats();
    if (p) return p;
    const Duration left = deadline - clock_();
    if (left <= Duration()) return std::optional<std::vector<uint8_t>>();
    OM_ASSIGN_OR_RETURN(const std::string bytes, port_.Read(512, left));
    reader_.Append(bytes);
  }
}

Status P2osDriver::Handshake(int baud) {
  OM_RETURN_IF_ERROR(port_.SetBaud(baud));
  port_.Flush();
  reader_.Clear();
  const Duration wait = Duration::FromSeconds(options_.reply_timeout_s);
  // Expects a reply whose payload starts with `first` (other packets skipped).
  auto expect = [&](uint8_t first) -> Result<std::optional<std::vector<uint8_t>>> {
    const Time deadline = clock_() + wait;
    while (clock_() < deadline) {
      OM_ASSIGN_OR_RETURN(auto p, NextPacket(deadline - clock_()));
      if (!p) break;
      if (!p->empty() && (*p)[0] == first) return p;
      if (p2os::IsSip(*p)) {  // a session left open by a previous client
        OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kClose)));
        return std::optional<std::vector<uint8_t>>();
      }
    }
    return std::optional<std::vector<uint8_t>>();
  };
  bool synced = false;
  for (int attempt = 0; attempt < 3 && !synced; ++attempt) {
    OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kSync0)));
    OM_ASSIGN_OR_RETURN(auto p, expect(p2os::kSync0));
    synced = p.has_value() && p->size() == 1;
  }
  const std::string where = "P2OS '" + options_.port + "' at " + std::to_string(baud) + " baud";
  if (!synced) return Unavailable(where + ": no SYNC0 echo");
  OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kSync1)));
  OM_ASSIGN_OR_RETURN(auto s1, expect(p2os::kSync1));
  if (!s1) return Unavailable(where + ": no SYNC1 echo");
  OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kSync2)));
  OM_ASSIGN_OR_RETURN(auto s2, expect(p2os::kSync2));
  if (!s2) return Unavailable(where + ": no SYNC2 reply");
  // SYNC2 carries three NUL-terminated strings: name, class, subclass.
  std::string name;
  for (size_t i = 1; i < s2->size(); ++i) {
    const char c = static_cast<char>((*s2)[i]);
    if (c == '\0') {
      if (i + 1 < s2->size()) name += ' ';
    } else if (c >= 0x20 && c < 0x7F) {
      name += c;
    }
  }
  stats_.robot_name = name;
  OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kOpen)));
  OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kPulse)));
  OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kEnable, 1)));
  stats_.baud = baud;
  return Status::Ok();
}

Status P2osDriver::Connect() {
  Disconnect();
  Status last = Unavailable("P2OS '" + options_.port + "': no baud rate to try");
  OM_ASSIGN_OR_RETURN(port_, [&]() -> Result<SerialPort> {
    Result<SerialPort> p = SerialPort::Open(options_.port, options_.bauds.front());
    if (!p.ok()) {
      ++stats_.failed_connects;
      stats_.last_error = p.status().message();
    }
    return p;
  }());
  for (int baud : options_.bauds) {
    last = Handshake(baud);
    if (last.ok()) {
      ++stats_.connects;
      have_session_pose_ = false;
      return Status::Ok();
    }
  }
  ++stats_.failed_connects;
  stats_.last_error = last.message();
  Disconnect();
  return last;
}

Result<std::optional<Odometry>> P2osDriver::ReadOdometry(Duration timeout) {
  if (!port_.is_open()) return Unavailable("P2OS '" + options_.port + "' is not connected");
  const Time deadline = clock_() + timeout;
  while (true) {
    const Duration left = deadline - clock_();
    if (left <= Duration()) return std::optional<Odometry>();
    Result<std::optional<std::vector<uint8_t>>> p = NextPacket(left);
    if (!p.ok()) {
      ++stats_.disconnects;
      stats_.last_error = p.status().message();
      return p.status();
    }
    if (!*p) return std::optional<Odometry>();
    if (!p2os::IsSip(**p)) continue;  // e.g. late handshake echoes
    Result<p2os::Sip> sip = p2os::ParseSip(**p);
    if (!sip.ok()) {
      ++stats_.malformed;
      stats_.last_error = "P2OS '" + options_.port + "': " + sip.status().message();
      continue;
    }
    const p2os::Sip& s = *sip;
    if (!have_session_pose_) {
      x_mm_ = s.x_raw;
      y_mm_ = s.y_raw;
      th_units_ = s.th_raw;
    } else {
      x_mm_ += Wrap(int64_t{s.x_raw} - last_sip_.x_raw, 32768);
      y_mm_ += Wrap(int64_t{s.y_raw} - last_sip_.y_raw, 32768);
      th_units_ += Wrap(int64_t{s.th_raw} - last_sip_.th_raw, 4096);
    }
    const Pose2 X_SB{x_mm_ * 1e-3, y_mm_ * 1e-3, NormalizeAngle(th_units_ * kRadPerUnit)};
    if (!have_session_pose_) {
      // First SIP of a session: O is the first session's frame; a later
      // session starts where the previous one ended.
      X_OS_ = have_pose_ ? X_OB_ * X_SB.Inverse() : Pose2::Identity();
    }
    Odometry o;
    o.stamp = clock_();
    o.X_OB = X_OS_ * X_SB;
    if (have_pose_ && have_session_pose_) {
      const WheelDistances w = WheelDistancesBetween(X_OB_, o.X_OB, options_.wheel_base_m);
      o.left_m = w.left_m;
      o.right_m = w.right_m;
    }
    have_session_pose_ = have_pose_ = true;
    X_OB_ = o.X_OB;
    last_sip_ = s;
    ++stats_.sips;
    return std::optional<Odometry>(o);
  }
}

Result<VelocityCommand> P2osDriver::SendVelocity(const VelocityCommand& command) {
  VelocityCommand c = command;
  if (!std::isfinite(c.linear_mps) || !std::isfinite(c.angular_radps)) {
    return InvalidArgument("velocity command is not finite");
  }
  c.linear_mps = std::clamp(c.linear_mps, -options_.max_linear_mps, options_.max_linear_mps);
  c.angular_radps = std::clamp(c.angular_radps, -options_.max_angular_radps, options_.max_angular_radps);
  if (options_.command_mode == "vel2") {
    const double half = 0.5 * c.angular_radps * options_.wheel_base_m;
    auto units = [](double mps) { return static_cast<int8_t>(std::clamp(std::lround(mps * 1000.0 / 20.0), -127L, 127L)); };
    const uint8_t p[4] = {p2os::kVel2, p2os::kArgInt, static_cast<uint8_t>(units(c.linear_mps + half)),
                          static_cast<uint8_t>(units(c.linear_mps - half))};
    OM_RETURN_IF_ERROR(Send(p2os::Frame(p)));
  } else {
    OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(p2os::kVel, static_cast<int>(std::lround(c.linear_mps * 1000.0)))));
    OM_RETURN_IF_ERROR(Send(p2os::CommandPacket(
        p2os::kRvel, static_cast<int>(std::lround(c.angular_radps * 180.0 / std::numbers::pi)))));
  }
  return c;
}

Status P2osDriver::SendStop() { return Send(p2os::CommandPacket(p2os::kStop)); }
Status P2osDriver::SendEStop() { return Send(p2os::CommandPacket(p2os::kEStop)); }
Status P2osDriver::Pulse() { return Send(p2os::CommandPacket(p2os::kPulse)); }

Status P2osDriver::Close() {
  if (!port_.is_open()) return Status::Ok();
  Status s = SendStop();
  if (s.ok()) s = Send(p2os::CommandPacket(p2os::kClose));
  Disconnect();
  return s;
}

void P2osDriver::Disconnect() {
  port_.Close();
  reader_.Clear();
}

P2osBase::P2osBase(P2osOptions options, std::function<void(const Odometry&)> on_odometry,
                   std::function<Time()> clock)
    : driver_(std::move(options), clock), on_odometry_(std::move(on_odometry)), clock_(std::move(clock)) {}

P2osBase::~P2osBase() { Shutdown(); }

void P2osBase::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void P2osBase::Shutdown() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

Status P2osBase::Send(const VelocityCommand& command) {
  std::lock_guard<std::mutex> lock(io_mu_);
  if (!driver_.connected()) return Unavailable("P2OS base '" + driver_.options().port + "' is not connected");
  OM_ASSIGN_OR_RETURN(const VelocityCommand sent, driver_.SendVelocity(command));
  last_command_ = clock_();
  moving_ = sent.linear_mps != 0 || sent.angular_radps != 0;
  return Status::Ok();
}

Status P2osBase::Stop() {
  std::lock_guard<std::mutex> lock(io_mu_);
  moving_ = false;
  if (!driver_.connected()) return Unavailable("P2OS base '" + driver_.options().port + "' is not connected");
  return driver_.SendStop();
}

DeviceHealth P2osBase::health() const {
  std::lock_guard<std::mutex> lock(mu_);
  return health_;
}

P2osStats P2osBase::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

p2os::Sip P2osBase::last_sip() const {
  std::lock_guard<std::mutex> lock(mu_);
  return sip_;
}

void P2osBase::Run() {
  const P2osOptions& o = driver_.options();
  Time last_sip = clock_(), last_pulse = clock_();
  auto publish = [&](bool connected, const std::string& error, bool dead) {
    std::lock_guard<std::mutex> lock(mu_);
    health_.connected = connected;
    if (!error.empty()) health_.last_error = error;
    if (dead) ++health_.dead_reports;
    stats_ = driver_.stats();
    stats_.watchdog_stops = watchdog_stops_;
    sip_ = driver_.last_sip();
  };
  while (!stop_) {
    if (!driver_.connected()) {
      Status s;
      {
        std::lock_guard<std::mutex> lock(io_mu_);
        s = driver_.Connect();
        moving_ = false;
      }
      if (!s.ok()) {
        publish(false, s.message(), false);
        Sleep(stop_, o.reconnect_period_s);
        continue;
      }
      last_sip = last_pulse = clock_();
      publish(true, "", false);
    }
    Result<std::optional<Odometry>> r = driver_.ReadOdometry(Duration::FromMilliseconds(20));
    const Time now = clock_();
    if (!r.ok() || (!*r && now - last_sip > Duration::FromSeconds(o.sip_timeout_s))) {
      {
        std::lock_guard<std::mutex> lock(io_mu_);
        driver_.Disconnect();
      }
      publish(false, (r.ok() ? "P2OS '" + o.port + "': no SIP for " + std::to_string(o.sip_timeout_s) + " s"
                             : r.status().message()) + "; robot declared dead, reconnecting", true);
      Sleep(stop_, o.reconnect_period_s);
      continue;
    }
    if (*r) {
      last_sip = now;
      on_odometry_(**r);
      std::lock_guard<std::mutex> lock(mu_);
      health_.last_data = now;
    }
    {
      std::lock_guard<std::mutex> lock(io_mu_);
      if (now - last_pulse > Duration::FromSeconds(o.pulse_period_s)) {
        (void)driver_.Pulse();
        last_pulse = now;
      }
      if (moving_ && now - last_command_ > Duration::FromSeconds(o.watchdog_s)) {
        (void)driver_.SendStop();
        moving_ = false;
        ++watchdog_stops_;
      }
    }
    publish(true, "", false);
  }
  {
    std::lock_guard<std::mutex> lock(io_mu_);
    (void)driver_.Close();
  }
  publish(false, "", false);
}

}  // namespace omnimerge::hw
