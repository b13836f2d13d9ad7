# The seeds' robot on real hardware: `omnimerge run ... --hw hw/p3dx.hw.yaml`
# (format: docs/hw.md, version 1). Relative paths are relative to this file.
# To try it without the robot, start the emulators with matching links:
#   omnimerge hw emulate p2os --link /tmp/omnimerge-p3dx &
#   omnimerge hw emulate urg --link /tmp/omnimerge-urg-front &
#   omnimerge hw emulate urg --link /tmp/omnimerge-urg-rear &
# and point the ports below at those links.
version: 1
name: pioneer-p3dx
latency: 0.15          # s, measurements up to Now() have arrived
give_up: 0             # s a device may stay dead before the run fails (0 = never)
base:
  spec: {length: 0.51, width: 0.43, wheel_base: 0.33, wheel_radius: 0.0975,
         max_linear: 1.2, max_angular: 5.2, max_linear_accel: 1.0, max_angular_accel: 3.5}
  p2os:
    port: /dev/ttyUSB0
    bauds: [9600, 115200]  # probed in order
    command_mode: vel_rvel # or vel2
    pulse_period: 0.5      # s
    watchdog: 0.5          # s without a command: STOP
lasers:
  - id: laser_front
    pose: [0.17, 0, 0]
    height: 0.30
    urg: {port: /dev/ttyACM0, baud: 115200}
  - id: laser_rear
    pose: [-0.17, 0, 3.14159265]
    height: 0.30
    urg: {port: /dev/ttyACM1, baud: 115200}
cameras:
  - id: omnicam
    pose: [0, 0, 0]
    height: 0.75
    camera: {source: /dev/video0, calibration: omnicam.calibration.yaml, fps: 10}
