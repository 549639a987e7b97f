# A task with one mistake; the test suite expects exactly these findings (code@line:column):
# expect: TC307@14:7
tcmpc: 1
robot:
  model: kuka_lwr4
  tool: {tip: [0, 0, 0.10]}
  frozen: {A6: 0}
  limits: {joints: {A2: {torque_rate: 1000}}}
  q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]
task:
  start: [0.45, -0.30, 0.50]
  path:
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
    - line: {to: [0.70, 0.20, 0.50]}    # the curvature jumps from 4 1/m to 0 here, crossed as fast as the arm can
