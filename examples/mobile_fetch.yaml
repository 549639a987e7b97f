# yaml-language-server: $schema=../schemas/task.schema.json
#
# A mobile manipulator: the LWR-IV on a holonomic base (x, y and heading joints in front of the arm's) runs its
# tool tip 2.8 m along a shelf, far longer than the arm's reach, then turns in towards the shelf's front, meets it
# tangentially and presses a label on with 10 N over 10 cm before it leaves. The base drives along the shelf while
# the arm keeps the tip on the path; base and arm share the motion through the redundancy resolution (the base's
# joints weigh 2: the arm moves first). The base's footprint is a collision body: it keeps clear of the shelf's
# plinth. The label presser's flat face may go at most 0.5 mm into the shelf's front, so the tool is held within
# 2.5 deg of the front's normal on the whole path (tilted 2.5 deg its 10 mm rim goes 0.44 mm in).
tcmpc: 1
name: mobile-fetch

robot:
  model: kuka_lwr4
  base:
    xyz: [0.1, 0, 0.4]                  # the arm's mount on top of the base, 10 cm ahead of its centre
    mobile:
      kind: holonomic
      x: [-0.5, 0.5]
      y: [-2.0, 2.0]
      yaw: [-90, 90]
      velocity: 0.5
      acceleration: 1.0
      footprint: [0.6, 0.5, 0.4]
      mass: 30
      force: 120                        # [N] per axis: about 2.5 m/s^2 for the base and the arm together
      weight: 2
  tool:
    tip: [0, 0, 0.10]
    shape: {cylinder: {radius: 0.01, length: 0.10}}
  frozen: {A6: 0}

scene:
  clearance: 0.01
  obstacles:
    - name: shelf
      box: [0.3, 4.0, 1.6]
      pose: {xyz: [1.05, 0, 0.8]}
    - name: plinth
      box: [0.1, 4.0, 0.1]
      pose: {xyz: [0.85, 0, 0.05]}
  surfaces:
    - name: front
      obstacle: shelf
      point: [0.9, 0, 0.8]
      normal: [-1, 0, 0]

task:
  start: [0.7, -1.4, 0.8]
  path:
    - line: {to: [0.7, 1.4, 0.8]}
      tool_axis: {max_tilt: 2.5, direction: [1, 0, 0]}   # towards the shelf, as on its front
    - arc: {to: [0.8, 1.5, 0.8], center: [0.8, 1.4, 0.8]}
      tool_axis: {max_tilt: 2.5, direction: [1, 0, 0]}
    - arc: {to: [0.9, 1.6, 0.8], center: [0.8, 1.6, 0.8]}
      tool_axis: {max_tilt: 2.5, direction: [1, 0, 0]}
    - line: {to: [0.9, 1.7, 0.8]}
      contact: front
      tool_axis: {max_tilt: 2.5}
      force: {normal: 10, ramp: 0.03}
    - arc: {to: [0.8, 1.8, 0.8], center: [0.8, 1.7, 0.8]}
      tool_axis: {max_tilt: 2.5, direction: [1, 0, 0]}

planner:
  method: dynamic
  samples: 11
  seed: 0
  time_limit: 600
  step: 0.001                           # half the default: the 10 cm arcs at the end of a 3.4 m path

output:
  rate: 1000
