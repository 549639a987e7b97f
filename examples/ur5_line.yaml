# yaml-language-server: $schema=../schemas/task.schema.json
#
# A Universal Robots UR5 draws a line on a table with a pen, pressing 3 N, around a 15 cm post that stands on the
# table: straight towards the post's side, a quarter circle around it 8 cm from its surface, and straight on past
# it. The pen, the wrist and the forearm have to keep clear of the post while the tip goes round it (6 joints,
# three degrees of redundancy: the pen's roll free, its tilt within 15 deg of the table's normal on the way down
# and on the paper, where its rounded tip goes at most 0.34 mm in). The pen comes down onto the table in an arc and
# leaves it in an arc, tangentially (smooth transitions). The arm's collision bodies are its URDF's meshes (example-robot-data:
# `pip install 'tcmpc[robots]'`).
tcmpc: 1
name: ur5-line

robot:
  model: ur5
  tool:
    tip: [0, 0, 0.12]                   # a pen on the flange (tool0)
    shape: {capsule: {radius: 0.01, length: 0.10}}   # its rounded tip ends at the tool tip
    mass: 0.05

scene:
  clearance: 0.01
  obstacles:
    - name: table
      box: [1.4, 1.4, 0.05]
      pose: {xyz: [0.3, 0, -0.025]}
    - name: post
      cylinder: {radius: 0.04, length: 0.15}
      pose: {xyz: [0.58, 0.0, 0.075]}
  surfaces:
    - name: paper
      obstacle: table
      point: [0.5, 0, 0]
      normal: [0, 0, 1]

task:
  start: [0.46, -0.30, 0.10]
  path:
    - arc: {to: [0.46, -0.20, 0.0], center: [0.46, -0.20, 0.10]}
      tool_axis: {max_tilt: 15, direction: [0, 0, -1]}   # down, as on the paper
    - line: {to: [0.46, 0.0, 0.0]}
      contact: paper
      tool_axis: {max_tilt: 15}
      force: {profile: [[0, 0], [0.05, 3], [0.2, 3]]}   # rises over 5 cm, then 3 N on into the arc
    - arc: {to: [0.58, 0.12, 0.0], center: [0.58, 0.0, 0.0]}
      contact: paper
      tool_axis: {max_tilt: 15}
      force: {normal: 3}
    - line: {to: [0.70, 0.12, 0.0]}
      contact: paper
      tool_axis: {max_tilt: 15}
      force: {profile: [[0, 3], [0.07, 3], [0.12, 0]]}
    - arc: {to: [0.80, 0.12, 0.10], center: [0.70, 0.12, 0.10]}

planner:
  method: dynamic
  samples: 11
  seed: 0

output:
  rate: 1000
