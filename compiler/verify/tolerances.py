"""The tolerances of the certificate's checks: round-off slack, never a softening of a requirement."""

#: Largest task error |k(q) - y_d(s)| accepted at any sample [m].
TASK_ERROR_TOLERANCE = 1e-5
#: Slack on every limit and distance (round-off) [relative / m].
LIMIT_TOLERANCE = 1e-9
DISTANCE_TOLERANCE = 1e-6
#: Largest disagreement between the exported torques and the ones recomputed from q, q-dot, q-ddot [Nm].
TORQUE_CONSISTENCY = 1e-6
#: Continuity between consecutive samples: besides what the accelerations around them allow (times this slack), q may
#: disagree with the integral of q-dot by POSITION_CONSISTENCY [rad] and q-dot change by VELOCITY_CONSISTENCY
#: [rad/s] (where the acceleration peaks between two samples; a real jump is far larger).
CONTINUITY_SLACK = 1.5
POSITION_CONSISTENCY = 1e-7
VELOCITY_CONSISTENCY = 1e-3
#: Largest velocity at a point of rest [rad/s] and largest desired force where contact is made or broken at speed
#: (interpolated at the transition point from the samples around it) [N].
REST_VELOCITY = 1e-9
#: Largest speed of the tool tip along the pressed surface [m/s] at a stop where a force is built up or released
#: (its reference moves into the compliant surface there, not along it).
REST_TIP_SPEED = 1e-5
TRANSITION_FORCE = 0.05
#: Largest joint-space gap between the end and the start of a cyclic task [rad].
CLOSURE_TOLERANCE = 1e-6
