format: btfkit.schedule/1
order: optimized
sampling:
  name: "small"
  views:
    - {id: 0, theta_deg: 0, phi_deg: 0}
    - {id: 1, theta_deg: 40, phi_deg: 0}
    - {id: 2, theta_deg: 40, phi_deg: 180}
  lights:
    - {id: 0, theta_deg: 30, phi_deg: 0}
    - {id: 1, theta_deg: 30, phi_deg: 180}
rig:
  name: "arm4"
  kinematics: "arm4"
  camera_azimuth_deg: 0
  min_separation_deg: 6
  settle_s: 0.25
  exposure_s: 0.1
  axes:
    turntable: {min: -360, max: 360, max_rate_deg_per_min: 3600, accel_deg_per_s2: 90, home: min, controller: "main", letter: X, steps_per_deg: 80}
    camera_tilt: {min: 0, max: 80, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: "main", letter: Y, steps_per_deg: 80}
    light_azimuth: {min: 0, max: 360, max_rate_deg_per_min: 2400, accel_deg_per_s2: 60, home: min, controller: "main", letter: Z, steps_per_deg: 80}
    light_tilt: {min: 0, max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: "main", letter: A, steps_per_deg: 80}
  controllers:
    "main": {address: "/dev/ttyUSB0", baud: 115200, trigger: coolant, trigger_pin: 0, trigger_pulse_s: 0.05, homing: true, soft_limits: true, hard_limits: false, homing_pulloff_deg: 1, homing_seek_deg_per_min: 600, homing_feed_deg_per_min: 60}
steps:
  - {view: 2, light: 1, axes: {turntable: -180, camera_tilt: 40, light_azimuth: 0, light_tilt: 30}, move_s: 3.667, t_s: 4.017}
  - {view: 0, light: 1, axes: {turntable: -97.5, camera_tilt: 0, light_azimuth: 82.5, light_tilt: 30}, move_s: 2.729, t_s: 7.096}
  - {view: 1, light: 1, axes: {turntable: 0, camera_tilt: 40, light_azimuth: 180, light_tilt: 30}, move_s: 3.104, t_s: 10.55}
  - {view: 2, light: 0, axes: {turntable: -180, camera_tilt: 40, light_azimuth: 180, light_tilt: 30}, move_s: 3.667, t_s: 14.567}
  - {view: 0, light: 0, axes: {turntable: -277.5, camera_tilt: 0, light_azimuth: 82.5, light_tilt: 30}, move_s: 3.104, t_s: 18.021}
  - {view: 1, light: 0, axes: {turntable: -360, camera_tilt: 40, light_azimuth: 0, light_tilt: 30}, move_s: 2.729, t_s: 21.1}
excluded: []
estimate: {moves_s: 19, total_s: 21.1, captures: 6}
