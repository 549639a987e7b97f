# yaml-language-server: $schema=../schemas/task.schema.json
#
# Experiment 2 of the source document: nonsmooth transitions between free motion and contact.
# Same robot and scene as whiteboard_smooth.yaml, but the path meets the whiteboard at an angle and leaves it
# at an angle. Huang and McClamroch allow that only with zero velocity at the transition points, so both
# transitions are stops: the task is solved as three subproblems that start and end at rest, and the 10 N
# force is built up and released while the robot stands still on the board.
# The lamp hangs 5.5 cm higher than in whiteboard_smooth.yaml, above the forearm's way with the marker held.
tcmpc: 1
name: whiteboard-nonsmooth

robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool:
    tip: [0, 0, 0.10]
    shape: {capsule: {radius: 0.01, length: 0.08}}   # a marker: its rounded tip ends at the tool tip
  frozen: {A6: 0}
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
    - line: {to: [0.70, -0.05, 0.50]}   # meets the board at 45 deg: a nonsmooth transition
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board
      stop: true
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      tool_axis: {max_tilt: 15}             # the marker within 15 deg of the board's normal
      force: {normal: 10}                # built up at rest at the start, released at rest at the end
      speed: {target: 0.1}               # a writing speed [m/s], reached and left on the board (it starts and ends at rest)
      stop: true
    - line: {to: [0.45, 0.45, 0.50]}    # leaves the board at 45 deg
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board

planner:
  method: dynamic
  samples: 11
  seed: 0

output:
  rate: 1000
