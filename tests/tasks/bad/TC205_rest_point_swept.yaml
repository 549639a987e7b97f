# A task with one mistake; the test suite expects exactly these findings (code@line:column):
# expect: TC205@13:15
tcmpc: 1
robot:
  model: kuka_lwr4
  tool: {tip: [0, 0, 0.10], shape: {cylinder: {radius: 0.01, length: 0.10}}}
  frozen: {A6: 0}
  q_init: [-23.48, -11.49, -9.92, 84.82, -4.15, -59.12]
scene:
  obstacles:
    - name: part
      sphere: {radius: 0.05}
      motion: [{t: 0.0, xyz: [0.45, 0.6, 0.5]}, {t: 2.0, xyz: [0.45, 0.0, 0.5]}, {t: 3.0, xyz: [0.9, 0.0, 0.5]}]
task:
  start: [0.45, -0.30, 0.50]
  path:
    - line: {to: [0.45, 0.30, 0.50]}
