"""Named tolerances and thresholds, in one place so that lint, planner and verifier agree.

Every number here is part of the contract with users: changing one changes which task files pass lint or which
plans pass the certificate. Each is tested on both sides of its threshold.
"""

import math

# --- task files ------------------------------------------------------------------------------------------------
#: Largest task file read [bytes]. Task files are hand-written; a bigger file is almost surely not one, and
#: parsing it would take seconds.
MAX_TASK_FILE_BYTES = 512 * 1024
#: Largest number of YAML nodes a task file may hold, and expand to once aliases are followed (guards against
#: alias bombs, and bounds the work on a large file). A task file needs a few hundred.
MAX_TASK_NODES = 10_000
#: Deepest nesting of YAML collections accepted.
MAX_TASK_DEPTH = 64
#: Largest URDF file read [bytes].
MAX_URDF_BYTES = 16 * 1024 * 1024

# --- the format's physical bounds (the task model declares them per field; the loader checks them, TC002) ---------
#: Largest |coordinate| of a point or translation [m]: a work cell fits in a kilometre.
MAX_COORDINATE = 1000.0
#: Largest |coordinate| of the tool tip in the flange frame [m].
MAX_TOOL_OFFSET = 10.0
#: Largest size (extent, radius, length) of a shape [m]; the smallest is MIN_SIZE (TC201).
MAX_SIZE = 1000.0
#: Smallest size of a shape [m] (TC201): below it a collision query says nothing useful.
MIN_SIZE = 1e-6
#: Largest |component| of a direction (a normal, an axis, a tangent); its length does not matter.
MAX_DIRECTION = 1000.0
#: A direction shorter than this is zero (TC201).
MIN_DIRECTION_NORM = 1e-9
#: Largest |angle| of an orientation or a joint [deg] (or |position| of a prismatic joint [m]).
MAX_ANGLE = 360.0
#: Largest |force| [N].
MAX_FORCE = 1e4
#: Largest joint torque limit [Nm].
MAX_TORQUE = 1e4
#: Largest joint velocity limit [deg/s].
MAX_JOINT_VELOCITY = 1e5
#: Largest time [s]: a day.
MAX_TIME = 86400.0
#: Largest tool mass [kg].
MAX_MASS = 1000.0
#: Number of full turns of a circle segment.
MAX_TURNS = 100
#: Number of path segments, points of one spline, obstacles, surfaces, people, waypoints of one motion, points of one
#: force profile.
MAX_SEGMENTS = 100
MAX_SPLINE_POINTS = 1000
MAX_OBSTACLES = 200
MAX_SURFACES = 200
MAX_HUMANS = 20
MAX_WAYPOINTS = 1000
MAX_PROFILE_POINTS = 1000
#: Largest |integer| read where the model gives no bound of its own (2^53: every such integer is a float too).
MAX_INTEGER = 2**53

# --- geometry ----------------------------------------------------------------------------------------------------
#: Shortest segment accepted [m].
MIN_SEGMENT_LENGTH = 1e-6
#: How far an arc's end may be from the circle through its start [m].
ARC_RADIUS_TOLERANCE = 1e-6
#: sin of the smallest angle between (start - center) and (to - center) for an arc to define its own plane;
#: below it the three points are collinear and the arc needs `normal`.
ARC_COLLINEAR_SINE = 1e-9
#: How far a point may be from where it should be (a path that must close, q_init vs start) [m].
POINT_TOLERANCE = 1e-6

# --- junctions and transitions (Huang and McClamroch) ------------------------------------------------------------
#: Largest angle between the unit tangents on both sides of a junction that still counts as tangent-continuous
#: [rad]. Above it the junction is a corner and needs a stop (TC302). 1e-3 rad = 0.057 deg: a corner the robot
#: would round off by less than 1 µm at 1 mm of path.
CORNER_ANGLE_TOLERANCE = 1e-3
#: Largest desired force at a transition point crossed at nonzero speed [N] (HM001).
TRANSITION_FORCE_TOLERANCE = 1e-6
#: Largest |t . n| (sine of the angle between the path tangent and the surface's tangent plane) at a transition
#: point crossed at nonzero speed (HM002). 1e-3 = 0.057 deg.
TRANSITION_TANGENT_TOLERANCE = 1e-3
#: Largest jump of the desired force at a junction crossed at nonzero speed inside a contact [N] (TC403).
FORCE_JUMP_TOLERANCE = 1e-6

# --- surfaces ----------------------------------------------------------------------------------------------------
#: Largest distance of a contact segment's points from its surface's plane [m] (TC304).
SURFACE_TOLERANCE = 1e-5
#: Step between the path points checked by the path rules (TC303, TC304, TC305) [m].
PATH_CHECK_STEP = 0.005
#: Most path points the path rules check (TC304, TC305, the reach test of TC303): on a path longer than
#: PATH_CHECK_STEP times this, the points are spread evenly instead, so that lint's work does not grow with the path.
MAX_PATH_CHECK_POINTS = 20_000
#: Most path points at which TC303 runs inverse kinematics, spread evenly along the path, segment ends included.
MAX_IK_POINTS = 200
#: Most inverse-kinematics iterations TC303 runs in all (a reachable point takes a few, an unreachable one up to 100
#: per start, 17 starts); when they are spent, the remaining points are left to the planner.
MAX_IK_ITERATIONS = 2000
#: Sliding speed [m/s] that regularises the Coulomb friction of the exported feed-forward: the friction force is
#: -mu |f_d| v_t / sqrt(|v_t|^2 + FRICTION_SPEED^2) (v_t the tip's velocity along the surface), so that it fades
#: to zero continuously as the tool comes to rest (71 % of mu |f_d| at this speed, 99.5 % at ten times it).
FRICTION_SPEED = 0.01
#: Where a plan ends, the references' depth in a compliant surface returns to 0 over this many of its time constants
#: b_s / k_s ...
SETTLE_TIME_CONSTANTS = 5.0
#: ... before the plan's last this many samples, which stay on the path (at rest).
END_SAMPLES_AT_REST = 3

#: Deepest the tool's collision shape may go into the obstacle of its contact surface [m], on a contact segment and
#: on the free segments that lead to and from it (where the tip reaches the surface). The tip presses on the
#: surface; a tilted flat-ended tool would dig its rim in: the tool may touch, never dig deeper than this.
CONTACT_PENETRATION = 0.5e-3
#: A contact counts as made while the force pressed on the surface is above this [N]: in the plan (f_d) as in
#: `tcmpc simulate` (MuJoCo's normal force); 17 um into a board of 3e4 N/m.
CONTACT_FORCE = 0.5
#: Where the path arrives at a pressed surface at zero force (and after a touch that did not close it), the
#: references stand this far off it [m] (along its normal) until the force builds up to CONTACT_FORCE: a
#: controller tracking them within this along the normal touches the surface when the plan's force makes the
#: contact, not on arriving. Measured in
#: simulation: 0.08 mm of tracking error along the normal on arriving at the whiteboard (nonsmooth example). It is
#: faded in and closed no faster than the limits' share the time law leaves (`tcmpc.model.standoff`).
REFERENCE_STANDOFF = 5e-4
#: The path touches a surface where it is at most this far off it [m] (on it up to rounding).
SURFACE_TOUCH = 1e-9

# --- robot -------------------------------------------------------------------------------------------------------
#: Largest distance between the tool tip at q_init and task.start [m] (TC104: "more than 1 mm off").
Q_INIT_TOLERANCE = 1e-3
#: Slack on joint position limits when checking a configuration that comes from a file [rad].
JOINT_LIMIT_SLACK = 1e-9
#: Position IK: converged when the tip is this close to its target [m].
IK_TOLERANCE = 1e-9
#: Smallest singular value of the position task Jacobian below which a configuration is singular [m/rad].
SINGULARITY_THRESHOLD = 1e-2

DEG = math.pi / 180.0
