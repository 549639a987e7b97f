# whiteboard_smooth.yaml 0.1 m lower (z = 0.40 m), without q_init: the start is found by inverse kinematics.
tcmpc: 1
name: whiteboard-smooth-low

robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool:
    tip: [0, 0, 0.10]
    shape: {capsule: {radius: 0.01, length: 0.08}}   # a marker: its rounded tip ends at the tool tip
  frozen: {A6: 0}                       # the wrist roll: it moves neither the tip nor the force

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
      pose: {xyz: [0.40, 0.05, 1.02]}
  surfaces:
    - name: board
      obstacle: whiteboard
      point: [0.70, 0, 0.5]
      normal: [-1, 0, 0]

task:
  start: [0.45, -0.30, 0.40]
  path:
    - arc: {to: [0.70, -0.05, 0.40], center: [0.45, -0.05, 0.40]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board
    - line: {to: [0.70, 0.20, 0.40]}
      contact: board
      tool_axis: {max_tilt: 15}             # the marker within 15 deg of the board's normal
      force: {normal: 10, ramp: 0.05}
    - arc: {to: [0.45, 0.45, 0.40], center: [0.45, 0.20, 0.40]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board

planner:
  method: dynamic
  samples: 11
  seed: 0

output:
  rate: 1000
