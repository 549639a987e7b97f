# yaml-language-server: $schema=../schemas/task.schema.json
#
# Experiment 1 of the source document: smooth transitions between free motion and contact.
# A KUKA LWR-IV on a table moves its tip in a horizontal plane (z = 0.5 m). The path meets the whiteboard
# tangentially, runs along it pressing 10 N into it, and leaves it tangentially: both transitions are smooth
# (zero force and a path tangent to the board there), so the robot crosses them without stopping.
# The tool is a marker held within 15 deg of the board's normal (tool_axis) on the whole path; its rounded tip
# touches the board, never deeper than 0.5 mm into it. The lamp hangs where the forearm of the elbow-up posture
# would pass with the marker held so: the planner has to move the elbow through the null space to get by.
tcmpc: 1
name: whiteboard-smooth

robot:
  model: kuka_lwr4
  base: {xyz: [0, 0, 0]}
  tool:
    tip: [0, 0, 0.10]
    shape: {capsule: {radius: 0.01, length: 0.08}}   # a marker: its rounded tip ends at the tool tip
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
      pose: {xyz: [0.40, 0.05, 0.965]}
  surfaces:
    - name: board
      obstacle: whiteboard
      point: [0.70, 0, 0.5]
      normal: [-1, 0, 0]

task:
  start: [0.45, -0.30, 0.50]
  path:
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      tool_axis: {max_tilt: 15}             # the marker within 15 deg of the board's normal
      force: {normal: 10, ramp: 0.05}
      speed: {target: 0.1}               # a writing speed [m/s]; the free arcs run as fast as the limits allow
    - arc: {to: [0.45, 0.45, 0.50], center: [0.45, 0.20, 0.50]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}   # towards the board

planner:
  method: dynamic
  samples: 11
  seed: 0

output:
  rate: 1000
