"""The time law: how fast to go along the found joint path.

`geometric` builds C2 joint paths q(lambda) from the planner's samples (split at its rest points), `coefficients`
the path dynamics tau = A(lambda) lambda-ddot + B(lambda) lambda-dot^2 + C(lambda) with the contact term,
`reference` toppra's time-optimal parametrization T*, `rated` the CasADi/IPOPT minimum-time law under every
limit, torque and acceleration rates included, `sampling` evaluates a law at the output rate (through a moving
average), `windows` finds when
configurations are free of moving obstacles, `piece` times one joint path between two rests, `dwell` the force
build-up at rest, `moves` the Ruckig approach and retract moves, and `law` times a whole task as parts in
order (`tcmpc.join` joins them into one Trajectory).
"""
