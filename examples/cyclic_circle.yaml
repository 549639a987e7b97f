# yaml-language-server: $schema=../schemas/task.schema.json
#
# A repetitive task: the LWR-IV wipes a circle on the whiteboard, pressing 5 N, over and over. cyclic: true asks
# for a plan that brings the joints back exactly to q_init, so that it can be repeated without drifting; the
# pseudoinverse alone would not come back (see `tcmpc plan --method naive`). The flat-ended tool may go at most
# 0.5 mm into the board, so it is held within 2.5 deg of the board's normal.
tcmpc: 1
name: cyclic-circle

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
  start: [0.70, -0.10, 0.50]
  cyclic: true
  path:
    - circle: {center: [0.70, 0.0, 0.50], normal: [1, 0, 0]}
      contact: board
      tool_axis: {max_tilt: 2.5}   # the flat 10 mm tool held flat: tilted 2.5 deg its rim goes 0.44 mm in
      force: {normal: 5, ramp: 0.05}

planner:
  method: kinematic
  seed: 0

output:
  rate: 1000
