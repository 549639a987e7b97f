# yaml-language-server: $schema=../schemas/task.schema.json
#
# The smooth whiteboard task (whiteboard_smooth.yaml) with people in the cell. A colleague stands beside the
# board, facing it; a visitor who stood talking with them walks off at t = 1.2 s at 1.2 m/s, past the end of the
# path and along the corridor behind the robot's base. The robot keeps ISO/TS 15066's protective separation
# distance S_p from both at every sample: every robot body stays 0.63 m (S_p at rest, with the default
# parameters: v_h = 1.6 m/s, T_r = 0.1 s, T_s from the robot's limits, Z_d = 0.05 m, Z_r = 0.01 m) from each
# person, and its speed towards a person is bounded by the distance left above that, divided by T_r + T_s / 2.
# The last arc moves the tool towards the visitor as they pass: the time law slows it down there (at the
# visitor's own times); walking 20 cm closer, the visitor breaks S_p along this plan (tests/test_separation.py).
# The people stand on the floor, 0.75 m below the table top (the world frame is on the table).
tcmpc: 1
name: whiteboard-with-person

robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool:
    tip: [0, 0, 0.10]
    shape: {capsule: {radius: 0.01, length: 0.08}}   # a marker: its rounded tip ends at the tool tip
  frozen: {A6: 0}                       # the wrist roll: it moves neither the tip nor the force
  q_init: [3.39, -18.35, -60.13, 111.08, -58.72, 67.97]   # A1 A2 E1 A3 A4 A5 [deg]: elbow up, tool along +x

scene:
  clearance: 0.01
  obstacles:
    - name: table
      box: [1.6, 1.2, 0.05]
      pose: {xyz: [0.3, 0, -0.025]}
    - name: wall
      box: [0.05, 2.0, 1.6]
      pose: {xyz: [0.745, 0, 0.8]}
    - name: whiteboard
      box: [0.02, 1.0, 0.8]
      pose: {xyz: [0.71, 0, 0.5]}
    - name: lamp
      cylinder: {radius: 0.06, length: 0.6}
      pose: {xyz: [0.40, 0.05, 0.965]}
  surfaces:
    - name: board
      obstacle: whiteboard
      point: [0.70, 0, 0.5]
      normal: [-1, 0, 0]
  humans:
    - name: colleague                   # a standing adult of 1.75 m (the default figure), facing the board
      pose: {xyz: [0.45, 1.55, -0.75], rpy: [0, 0, -90]}
    - name: visitor                     # talks with the colleague, then walks off at 1.2 m/s: past the path's
      motion:                           # end and along the corridor behind the robot's base
        - {t: 1.2, xyz: [0.1, 1.3, -0.75], rpy: [0, 0, 180]}
        - {t: 2.2, xyz: [-1.1, 1.3, -0.75], rpy: [0, 0, 180]}
        - {t: 4.533, xyz: [-1.1, -1.5, -0.75], rpy: [0, 0, -90]}

task:
  start: [0.45, -0.30, 0.50]
  path:
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      tool_axis: {max_tilt: 15}             # the marker within 15 deg of the board's normal
      force: {normal: 10, ramp: 0.05}
    - arc: {to: [0.45, 0.45, 0.50], center: [0.45, 0.20, 0.50]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board

planner:
  method: dynamic
  samples: 11
  seed: 0
  time_limit: 600                       # the people's 14 capsules make every collision query longer

output:
  rate: 1000
