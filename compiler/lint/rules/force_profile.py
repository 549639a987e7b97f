"""TC002 (schema) for force profiles: values that fit the schema but not the segment they are on.

A profile's distances must increase and lie on the segment (0 to its length); a ramp can be at most half the
segment's length (it rises over the first `ramp` metres and falls over the last).
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC002"


def check(context: LintContext) -> Iterator[Finding]:
    path = context.path
    for i, segment in enumerate(context.task.task.path):
        force = segment.force
        if force is None:
            continue
        length = path.segments[i].length if path is not None else None
        if force.profile is not None:
            previous = None
            for k, (d, _) in enumerate(force.profile):
                where = ("task", "path", i, "force", "profile", k, 0)
                if d < 0 or (length is not None and d > length + 1e-9):
                    bound = f" (the segment is {length:.4g} m long)" if length is not None else ""
                    yield Finding(CODE, where, f"profile distance {d:g} m is not on the segment{bound}")
                elif previous is not None and d <= previous:
                    yield Finding(
                        CODE,
                        where,
                        f"profile distance {d:g} m does not increase (after {previous:g} m)",
                        "list the profile's points in increasing distance along the segment",
                    )
                previous = d
        elif length is not None and force.ramp > length / 2 + 1e-12:
            yield Finding(
                CODE,
                ("task", "path", i, "force", "ramp"),
                f"ramp {force.ramp:g} m is longer than half the segment ({length / 2:.4g} m)",
                "the force rises over the first `ramp` metres and falls over the last: shorten the ramp",
            )
