# The complete example of the task-format page (design/task-format.md), kept here so that it is tested
# wherever the design folder is not beside the checkout.
tcmpc: 1                          # format version, required
name: whiteboard-smooth           # optional; defaults to the file name

robot:
  model: kuka_lwr4                # a built-in model; or  urdf: robots/my_arm.urdf  (relative to this file)
  base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}      # robot base in the world frame
  tool:
    tip: [0, 0, 0.10]             # task point, in the flange frame
    shape: {cylinder: {radius: 0.01, length: 0.10}}   # collision body along the flange z axis
  frozen: {A6: 0}                 # joints held fixed [deg] (A6 is the wrist roll); the task uses the others
  q_init: [0, 40, 0, -80, 0, 50]  # active joints A1 A2 E1 A3 A4 A5 [deg]; optional: if left out, IK from task.start
  limits:                         # optional; defaults are the model's
    velocity_scale: 1.0
    torque_scale: 1.0
    joints: {A2: {torque: 150}}   # per joint: position [deg], velocity [deg/s], torque [Nm]

scene:
  clearance: 0.01                 # minimum distance kept from every obstacle [m]
  obstacles:
    - name: table
      box: [1.6, 1.2, 0.05]       # full extents [m]
      pose: {xyz: [0.3, 0, -0.025]}
    - name: whiteboard
      box: [0.02, 1.0, 0.8]
      pose: {xyz: [0.71, 0, 0.5]}
    - name: lamp
      cylinder: {radius: 0.04, length: 0.5}
      pose: {xyz: [0.45, 0.1, 0.8], rpy: [0, 90, 0]}
  surfaces:
    - name: board
      obstacle: whiteboard        # the tool may touch this obstacle while in contact with the surface
      point: [0.70, 0, 0.5]
      normal: [-1, 0, 0]          # outward normal, pointing out of the obstacle

task:
  start: [0.45, -0.30, 0.50]      # tool tip at the start of the path, world frame
  path:                           # y_d(s): segments joined end to start, s = arc length
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      force: {normal: 10, ramp: 0.05}   # press 10 N into the surface; rise from 0 over the first
                                        # 0.05 m of the segment, fall back to 0 over the last 0.05 m
    - arc: {to: [0.45, 0.45, 0.50], center: [0.45, 0.20, 0.50]}

planner:
  method: dynamic                 # dynamic: state-time, second order, torque limits checked while planning
                                  # kinematic: first order (pure motion), time law applied afterwards
  samples: 11                     # N leaves, equispaced in s, ends included
  kp: 300
  kd: 50
  null_space_ratio: 1.0           # |null-space term| <= ratio * |range-space term|
  sddot_max: 1.0                  # c_max, bound on |s double dot|
  step: 0.002                     # integration step in s
  seed: 0
  time_limit: 60                  # seconds of planning before giving up

time_law:
  torque_margin: 0.02             # fraction of each torque limit kept in reserve
  force_rate: 50                  # N/s, how fast a force is built up or released while at rest

output:
  rate: 1000                      # samples per second in every exported table
  formats: [csv, fmu, c]
