// Pioneer P3-DX driver over P2OS/ARCOS (packets in hw/p2os_protocol.h).
//
// P2osDriver is synchronous: Connect() probes the configured baud rates with
// the SYNC0/SYNC1/SYNC2 handshake (closing a session a previous client left
// open), sends OPEN and ENABLE; ReadOdometry() turns each SIP into Odometry;
// SendVelocity() sends VEL+RVEL (or VEL2) clamped to the limits.
//
// Odometry: the SIP pose (15-bit mm, 12-bit heading) is unwrapped against the
// previous SIP into the odometry frame O = the robot's frame at the first
// connection; after a reconnection (the robot resets its pose on OPEN) the
// new session is chained to the last pose of the old one. left_m/right_m are
// the wheel distances of the arc between two consecutive poses (exact for a
// differential drive moving on an arc), with `wheel_base_m`.
//
// P2osBase runs the driver on a thread and implements omnimerge::Base: it
// sends PULSE every `pulse_period_s`, stops the base (STOP) when no command
// came for `watchdog_s` while moving, and reconnects after a hang-up or
// silence.
#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hw/p2os_protocol.h"
#include "hw/serial_port.h"
#include "hw/urg_driver.h"
#include "robot/measurements.h"
#include "robot/robot_interface.h"

namespace omnimerge::hw {

struct P2osOptions {
  std::string port = "/dev/ttyS0";       // device path
  std::vector<int> bauds = {9600, 115200};  // bit/s, probed in this order
  double max_linear_mps = 1.2;           // m/s, commands are clamped to this
  double max_angular_radps = 5.2;        // rad/s
  double wheel_base_m = 0.33;            // m, for left/right wheel distances
  std::string command_mode = "vel_rvel"; // "vel_rvel" (VEL + RVEL) or "vel2" (VEL2)
  double pulse_period_s = 0.5;           // s between PULSE keep-alives
  double watchdog_s = 0.5;               // s without a command before the base is stopped
  double reply_timeout_s = 0.2;          // s for one handshake reply
  double sip_timeout_s = 0.6;            // s without a SIP: the robot is dead
  double reconnect_period_s = 0.3;       // s between reconnection attempts

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("port", port, "device path");
    v("bauds", bauds, "bit/s, probed in order");
    v("max_linear", max_linear_mps, "m/s");
    v("max_angular", max_angular_radps, "rad/s");
    v("wheel_base", wheel_base_m, "m");
    v("command_mode", command_mode, "vel_rvel | vel2");
    v("pulse_period", pulse_period_s, "s");
    v("watchdog", watchdog_s, "s");
    v("reply_timeout", reply_timeout_s, "s");
    v("sip_timeout", sip_timeout_s, "s");
    v("reconnect_period", reconnect_period_s, "s");
  }
};

struct P2osStats {
  int64_t sips = 0;             // good SIPs turned into odometry
  int64_t bad_checksums = 0;    // packets dropped for a wrong checksum
  int64_t skipped_bytes = 0;    // garbage bytes skipped while resynchronising
  int64_t malformed = 0;        // packets with a good checksum but bad content
  int64_t connects = 0;
  int64_t failed_connects = 0;
  int64_t disconnects = 0;
  int64_t watchdog_stops = 0;   // STOPs sent because commands stopped
  int baud = 0;                 // bit/s of the current session
  std::string robot_name;       // from SYNC2: name, class, subclass
  std::string last_error;
};

class P2osDriver {
 public:
  explicit P2osDriver(P2osOptions options, std::function<Time()> clock = WallTime);
  Status Connect();
  Result<std::optional<Odometry>> ReadOdometry(Duration timeout);
  // Clamps to the limits and sends; returns the command as sent.
  Result<VelocityCommand> SendVelocity(const VelocityCommand& command);
  Status SendStop();
  Status SendEStop();
  Status Pulse();
  Status Close();  // STOP, CLOSE, closes the port
  void Disconnect();
  bool connected() const { return port_.is_open(); }
  const P2osStats& stats() const { return stats_; }
  const p2os::Sip& last_sip() const { return last_sip_; }
  const P2osOptions& options() const { return options_; }

 private:
  Status Send(const std::string& packet);
  Result<std::optional<std::vector<uint8_t>>> NextPacket(Duration timeout);
  Status Handshake(int baud);
  void SyncStats();

  P2osOptions options_;
  std::function<Time()> clock_;
  SerialPort port_;
  p2os::PacketReader reader_;
  P2osStats stats_;
  p2os::Sip last_sip_;
  bool have_session_pose_ = false;  // a SIP of this session was seen
  int64_t x_mm_ = 0, y_mm_ = 0, th_units_ = 0;  // unwrapped session pose
  Pose2 X_OS_;                      // session start S in O
  Pose2 X_OB_;                      // last pose
  bool have_pose_ = false;
};

class P2osBase : public Base {
 public:
  P2osBase(P2osOptions options, std::function<void(const Odometry&)> on_odometry,
           std::function<Time()> clock = WallTime);
  ~P2osBase() override;
  void Start();
  void Shutdown();
  Status Send(const VelocityCommand& command) override;
  Status Stop() override;
  DeviceHealth health() const;
  P2osStats stats() const;
  p2os::Sip last_sip() const;

 private:
  void Run();
  P2osDriver driver_;
  std::function<void(const Odometry&)> on_odometry_;
  std::function<Time()> clock_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mu_;     // health_, stats_, sip_
  std::mutex io_mu_;          // port writes and open/close
  DeviceHealth health_;
  P2osStats stats_;
  p2os::Sip sip_;
  Time last_command_;
  bool moving_ = false;       // the last command was non-zero (guarded by io_mu_)
  std::atomic<int64_t> watchdog_stops_{0};
};

}  // namespace omnimerge::hw
