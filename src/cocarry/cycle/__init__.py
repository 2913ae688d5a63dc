"""The Perception-Intention-Action cycle: the one place that runs model, planning and control.

``PIACycle.step(perception) -> (command, info)`` does, in order:

1. guards: stale, missing or non-finite input stops the robot within its limits
   (:mod:`cocarry.control.watchdog`);
2. intention: expiry and button presses (eq 12, :mod:`cocarry.cycle.intentions`), from
   where frame C is;
3. planning: the environment the intentions make, its route from wherever the pair is,
   and a waypoint in line of sight (:mod:`cocarry.cycle.navigator`);
4. perception: repulsion and attraction (eqs 2-7) and the human's force in frame C (eqs
   8-10);
5. awareness: implicit intention (eq 11), roles (Section V) and the desired force (eqs
   13-15);
6. action: the PD task controller, the limits and the collision monitor (Section VI);
   steps 4-6 are one call, plain or compiled (:mod:`cocarry.cycle.tick`,
   :mod:`cocarry.cycle.compiled`);
7. beyond the paper, the inference of unpressed intentions (:mod:`cocarry.cycle.unpressed`),
   and at their own lower rate the projections of each option
   (:mod:`cocarry.cycle.projections`).

The cycle is deterministic given its inputs and parameters and keeps all its memory in
itself; the same object runs against a simulator, a recording or a robot.
"""

from cocarry import lazy_exports

__all__ = ["PIACycle", "at_goal"]
__getattr__ = lazy_exports(
    __name__, {"PIACycle": "cocarry.cycle.pia", "at_goal": "cocarry.cycle.tick"}
)
