# yaml-language-server: $schema=../../schemas/task.schema.json
#
# A variant of examples/cyclic_circle.yaml for the batch benchmark: a smaller circle, another planner seed.
tcmpc: 1
name: cyclic-circle-small

robot:
  model: kuka_lwr4
  tool:
    tip: [0, 0, 0.10]
    shape: {cylinder: {radius: 0.01, length: 0.10}}
  frozen: {A6: 0}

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
  surfaces:
    - name: board
      obstacle: whiteboard
      point: [0.70, 0, 0.5]
      normal: [-1, 0, 0]

task:
  start: [0.70, -0.08, 0.50]
  cyclic: true
  path:
    - circle: {center: [0.70, 0.0, 0.50], normal: [1, 0, 0]}
      contact: board
      force: {normal: 5, ramp: 0.05}

planner:
  method: kinematic
  seed: 3

output:
  rate: 1000
