# yaml-language-server: $schema=../../schemas/task.schema.json
#
# A variant of examples/moving_obstacle.yaml for the batch benchmark: the line 2 cm lower and shorter, another seed.
tcmpc: 1
name: moving-obstacle-low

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
    - name: part
      sphere: {radius: 0.05}
      motion:
        - {t: 0.0, xyz: [0.40, 0.0, 0.50]}
        - {t: 1.5, xyz: [0.52, 0.0, 0.50]}
        - {t: 2.5, xyz: [0.95, 0.0, 0.50]}

task:
  start: [0.45, -0.28, 0.48]
  path:
    - line: {to: [0.45, 0.28, 0.48]}

planner:
  method: kinematic
  seed: 2

output:
  rate: 1000
