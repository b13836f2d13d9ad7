// A Pioneer P3-DX on a pseudo-terminal, answering P2OS/ARCOS
// (hw/p2os_protocol.h) and moving a simple kinematic differential-drive base,
// so a driver - ours or any other - can be pointed at it. `omnimerge hw
// emulate p2os` runs one.
//
// It answers SYNC0/1/2 only at its configured baud rate (at any other rate
// the driver set on the pty it answers garbage, as a mismatched line would),
// then OPEN, CLOSE, PULSE, ENABLE, VEL, RVEL, VEL2, STOP, E_STOP, SETV, SETRV,
// SETA, SETRA. While open it sends a standard SIP every `sip_period_s`.
// Firmware watchdog: no packet for `watchdog_s` stops the motors. The base
// accelerates within its limits; the true pose is kept in doubles, the SIP
// reports it rounded (1 mm, 2 pi/4096 rad). OPEN resets the reported pose to
// zero (the truth keeps its world frame).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "hw/p2os_protocol.h"
#include "hw/emulated_device.h"
#include "hw/pty_device.h"
#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::hw {

struct P2osEmulatorOptions {
  int baud = 9600;                   // bit/s the robot talks at
  double sip_period_s = 0.1;         // s between SIPs
  double wheel_base_m = 0.33;        // m
  double max_linear_mps = 1.2;       // m/s (firmware limit)
  double max_angular_radps = 5.2;    // rad/s
  double linear_accel_mps2 = 1.0;    // m/s^2
  double angular_accel_radps2 = 3.5; // rad/s^2
  double watchdog_s = 2.0;           // s without any packet: motors stop
  double battery_v = 12.6;           // V reported
  std::string link;                  // symlink kept pointing at the pty
  uint64_t seed = 1;
};

// The truth behind one SIP.
struct SentSip {
  Pose2 X_WB;                // true pose in the emulator's world frame
  Pose2 X_SB;                // true pose in the frame the SIP reports (the pose at OPEN)
  double left_m = 0;         // m, true left wheel distance since start (signed)
  double right_m = 0;        // m
  p2os::Sip sip;             // as encoded
  bool faulty = false;
};

class P2osEmulator : public EmulatedDevice {
 public:
  static Result<std::unique_ptr<P2osEmulator>> Start(P2osEmulatorOptions options);
  ~P2osEmulator() override;

  void SetStall(bool left, bool right);  // wheel stall flags reported

  std::vector<SentSip> sent() const;
  bool open() const { return open_; }
  bool motors_enabled() const { return enabled_; }
  double linear_mps() const;    // m/s, current true velocity
  double angular_radps() const; // rad/s
  int64_t estops() const { return estops_; }
  int64_t stops() const { return stops_; }
  int64_t pulses() const { return pulses_; }
  int64_t watchdog_trips() const { return watchdog_trips_; }

 private:
  explicit P2osEmulator(P2osEmulatorOptions options, std::unique_ptr<PtyDevice> pty);
  void Run();
  void Handle(const std::vector<uint8_t>& payload);
  void Step(double dt);
  void SendSip();

  P2osEmulatorOptions options_;
  bool stall_left_ = false, stall_right_ = false;
  std::vector<SentSip> sent_;
  // Robot state (emulator thread; atomics where read outside).
  int sync_ = 0;  // 0 none, 1 after SYNC0, 2 after SYNC1, 3 after SYNC2
  std::atomic<bool> open_{false}, enabled_{false};
  double v_ = 0, w_ = 0, v_cmd_ = 0, w_cmd_ = 0;   // m/s, rad/s
  double max_v_, max_w_, acc_v_, acc_w_;
  Pose2 X_WB_, X_WS_;                              // truth; session origin
  double left_m_ = 0, right_m_ = 0;
  std::atomic<int64_t> estops_{0}, stops_{0}, pulses_{0}, watchdog_trips_{0};
  std::chrono::steady_clock::time_point last_packet_{};
  p2os::PacketReader reader_;
};

}  // namespace omnimerge::hw
