# A task with one mistake; the test suite expects exactly these findings (code@line:column):
# expect: TC330@8:11
tcmpc: 1
robot:
  model: kuka_lwr4
  tool: {tip: [0, 0, 0.10], shape: {capsule: {radius: 0.01, length: 0.08}}}
  frozen: {A6: 0}
  q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]
scene:
  obstacles:
    - name: whiteboard
      box: [0.02, 1.0, 0.8]
      pose: {xyz: [0.71, 0, 0.5]}
  surfaces:
    - {name: board, obstacle: whiteboard, point: [0.70, 0, 0.5], normal: [-1, 0, 0]}
task:
  start: [0.45, -0.30, 0.50]
  path:
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # q_init points the tool down, 90 deg from it
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      force: {normal: 10, ramp: 0.05}
