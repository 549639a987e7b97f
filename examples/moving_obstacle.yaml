# yaml-language-server: $schema=../schemas/task.schema.json
#
# A part on a conveyor crosses the tool's path while the LWR-IV draws a straight line in free space: the robot
# has to let it pass (wait, slow down or back up along the path) before it crosses the conveyor's line.
# The part's motion is known in advance: it creeps across the path from t = 0 to 1.5 s, then leaves quickly.
tcmpc: 1
name: moving-obstacle

robot:
  model: kuka_lwr4
  tool:
    tip: [0, 0, 0.10]
    shape: {cylinder: {radius: 0.01, length: 0.10}}
  frozen: {A6: 0}
  q_init: [-23.48, -11.49, -9.92, 84.82, -4.15, -59.12]

scene:
  clearance: 0.01
  obstacles:
    - name: table
      box: [1.6, 1.2, 0.05]
      pose: {xyz: [0.3, 0, -0.025]}
    - name: part
      sphere: {radius: 0.05}
      motion:
        - {t: 0.0, xyz: [0.40, 0.0, 0.50]}
        - {t: 1.5, xyz: [0.52, 0.0, 0.50]}
        - {t: 2.5, xyz: [0.95, 0.0, 0.50]}

task:
  start: [0.45, -0.30, 0.50]
  path:
    - line: {to: [0.45, 0.30, 0.50]}

planner:
  method: kinematic
  seed: 0

output:
  rate: 1000
