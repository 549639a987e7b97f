# whiteboard_smooth.yaml with a flat-ended tool held within 2.5 deg of the board's normal on the whole path.
tcmpc: 1
name: whiteboard-smooth-flat-tool

robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool:
    tip: [0, 0, 0.10]
    shape: {cylinder: {radius: 0.01, length: 0.10}}   # flat-ended: tilted 2.5 deg its rim goes 0.44 mm in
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
      pose: {xyz: [0.40, 0.05, 1.02]}
  surfaces:
    - name: board
      obstacle: whiteboard
      point: [0.70, 0, 0.5]
      normal: [-1, 0, 0]

task:
  start: [0.45, -0.30, 0.50]
  path:
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
      tool_axis: {max_tilt: 2.5, direction: [1, 0, 0]}
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      tool_axis: {max_tilt: 2.5}
      force: {normal: 10, ramp: 0.05}
    - arc: {to: [0.45, 0.45, 0.50], center: [0.45, 0.20, 0.50]}
      tool_axis: {max_tilt: 2.5, direction: [1, 0, 0]}

planner:
  method: dynamic
  samples: 11
  seed: 0

output:
  rate: 1000
