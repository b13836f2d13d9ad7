version: 1
name: p3dx
latency: 0.15
give_up: 2
base:
  spec: {length: 0.51, width: 0.43, wheel_base: 0.33, wheel_radius: 0.0975, max_linear: 1.2, max_angular: 5.2}
  p2os: {port: /dev/ttyUSB0, bauds: [9600, 115200], command_mode: vel2, pulse_period: 0.5, watchdog: 0.5}
lasers:
  - {id: laser_front, pose: [0.17, 0, 0], height: 0.3, urg: {port: /dev/ttyACM0, baud: 115200}}
cameras:
  - {id: omnicam, pose: [0, 0, 0], height: 0.75, camera: {source: frames, calibration: cal.yaml, fps: 10}}
