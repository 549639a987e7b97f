# A task with one mistake; the test suite expects exactly these findings (code@line:column):
# expect: TC207@6:9
tcmpc: 1
robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool: {tip: [0, 0, 0.10], shape: {cylinder: {radius: 0.01, length: 0.10}}}
  frozen: {A6: 0}
  q_init: [-23.48, -11.49, -9.92, 84.82, -4.15, -59.12]
scene:
  obstacles:
    - {name: crate, box: [0.3, 0.3, 0.3], pose: {xyz: [0, 0, 0.1]}}
task:
  start: [0.45, -0.30, 0.50]
  path:
    - line: {to: [0.45, 0.30, 0.50]}
