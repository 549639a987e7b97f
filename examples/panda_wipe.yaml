# yaml-language-server: $schema=../schemas/task.schema.json
#
# Franka Emika's Panda wipes a table top. The arm stands on the table; its hand holds a sponge whose tip comes
# down onto the table in an arc, meets it tangentially, wipes a 30 cm stroke pressing 10 N, and leaves it
# tangentially: both transitions are smooth, so the arm crosses them without stopping. The arm's collision bodies
# are the meshes of its URDF (example-robot-data: `pip install 'tcmpc[robots]'`), its limits the URDF's and
# Franka's published acceleration, jerk and torque-rate limits. A shelf hangs over the far end of the stroke.
# The sponge's flat face may go at most 0.5 mm into the table, so it is held within 2.5 deg of the table's normal
# on the way down and on the table (its 10 mm rim goes 0.44 mm in at that tilt); leaving, it tilts as it needs to
# pass under the shelf.
tcmpc: 1
name: panda-wipe

robot:
  model: franka_panda
  tool:
    frame: panda_hand_tcp               # between the fingertips of the hand
    tip: [0, 0, 0.04]
    shape: {cylinder: {radius: 0.01, length: 0.04}}
    mass: 0.1

scene:
  clearance: 0.01
  obstacles:
    - name: table
      box: [1.2, 1.2, 0.05]
      pose: {xyz: [0.3, 0, -0.025]}
    - name: shelf
      box: [0.3, 0.6, 0.02]
      pose: {xyz: [0.8, 0, 0.45]}
  surfaces:
    - name: top
      obstacle: table
      point: [0.5, 0, 0]
      normal: [0, 0, 1]

task:
  start: [0.30, -0.15, 0.10]
  path:
    - arc: {to: [0.40, -0.15, 0.0], center: [0.40, -0.15, 0.10]}
      tool_axis: {max_tilt: 2.5, direction: [0, 0, -1]}   # down, as on the table
    - line: {to: [0.70, -0.15, 0.0]}
      contact: top
      tool_axis: {max_tilt: 2.5}        # the sponge flat on the table
      force: {normal: 10, ramp: 0.05}
    - arc: {to: [0.80, -0.15, 0.10], center: [0.70, -0.15, 0.10]}

planner:
  method: dynamic
  samples: 11
  seed: 0

output:
  rate: 1000
