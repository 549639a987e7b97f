# yaml-language-server: $schema=../../schemas/task.schema.json
#
# A variant of examples/whiteboard_nonsmooth.yaml for the batch benchmark: a shorter stroke on the board, 8 N, another seed.
tcmpc: 1
name: whiteboard-nonsmooth-short

robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool:
    tip: [0, 0, 0.10]
    shape: {cylinder: {radius: 0.01, length: 0.10}}
  frozen: {A6: 0}
  q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]   # A1 A2 E1 A3 A4 A5 [deg]: elbow up, tool pointing down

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
    - line: {to: [0.70, -0.05, 0.50]}   # meets the board at 45 deg: a nonsmooth transition
      stop: true
    - line: {to: [0.70, 0.15, 0.50]}
      contact: board
      force: {normal: 8}                # built up at rest at the start, released at rest at the end
      stop: true
    - line: {to: [0.45, 0.40, 0.50]}    # leaves the board at 45 deg

planner:
  method: dynamic
  samples: 11
  seed: 1

output:
  rate: 1000
