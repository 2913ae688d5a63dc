"""Inference of the intentions the person does not press (beyond the paper; off unless
``inference.enabled``).

A belief over :data:`~cocarry.model.inference.HYPOTHESES` follows the person's force: at
its own rate each hypothesis (no change, route not allowed, narrow passage, ...) is
projected, and the belief moves towards the hypotheses whose projections go the way the
person pulls. Once it is sure of one, the robot adopts it as if pressed, marked
``inferred`` (:meth:`~cocarry.cycle.intentions.ExplicitIntentions.press`); a real press
explains the force and resets the belief.
"""

from __future__ import annotations

import math

from cocarry.cycle.intentions import ExplicitIntentions
from cocarry.cycle.navigator import Navigator
from cocarry.cycle.projections import Projector
from cocarry.errors import PlanningError
from cocarry.events import Event
from cocarry.model.explicit import Environment, apply_intentions
from cocarry.model.inference import HYPOTHESES, BeliefTracker, expected_direction
from cocarry.model.intention import rotate_xy
from cocarry.params import InferenceParams
from cocarry.types import IntentionKind, Projection, Twist2D

XY = tuple[float, float]


class UnpressedIntentions:
    """The belief over what the person wants, and the projection of each hypothesis."""

    def __init__(
        self,
        params: InferenceParams,
        intentions: ExplicitIntentions,
        navigator: Navigator,
        projector: Projector,
    ) -> None:
        self.params = params
        self.intentions = intentions
        self.navigator = navigator
        self.projector = projector
        self.reset()

    def reset(self) -> None:
        self.tracker: BeliefTracker | None = None
        self.belief: tuple[float, ...] = ()
        self.hypotheses: tuple[Projection, ...] = ()

    def update(
        self,
        t: float,
        pose: tuple[float, float, float],
        c: XY,
        f_h: XY,
        twist: Twist2D,
        env: Environment,
        pressed: bool,
        events: list[Event],
    ) -> None:
        """Update the belief with the person's force ``f_h`` (frame C); adopt a hypothesis
        it is sure of. ``pressed``: a button was pressed this tick."""
        x, y, th = pose
        if self.tracker is None:
            self.tracker = BeliefTracker(self.params)
        tracker = self.tracker
        if pressed:
            tracker.reset(t)  # a button says it; the force is explained
            self.belief = tracker.belief
            return
        tracker.observe(rotate_xy(f_h[0], f_h[1], th))
        if tracker.due(t):
            # the velocity of frame C in the map
            v, omega = twist.v, twist.omega
            ox, oy = rotate_xy(c[0] - x, c[1] - y, -th)
            v_pair = rotate_xy(v - omega * oy, omega * ox, th)
            directions, projections = self._hypotheses(t, pose, c, env)
            expected = [
                None if d is None else expected_direction(d, v_pair, self.params.wanted_speed_mps)
                for d in directions
            ]
            tracker.update(t, expected)
            self.hypotheses = projections
        self.belief = tracker.belief
        kind = tracker.ready(t)
        if kind is not None:
            belief = max(tracker.belief)
            self.intentions.press(
                IntentionKind(kind), t, c[0], c[1], events, inferred=True, belief=belief
            )
            tracker.reset(t)
            self.belief = tracker.belief

    def _hypotheses(
        self, t: float, pose: tuple[float, float, float], c: XY, env: Environment
    ) -> tuple[list[XY | None], tuple[Projection, ...]]:
        """Per hypothesis, the direction its projection takes frame C (None: not possible
        now), and the projections themselves."""
        nav = self.navigator
        cx, cy = c
        options: dict[str, tuple[Environment, XY]] = {"none": (env, nav.waypoint)}
        passage = any(i.kind is IntentionKind.NARROW_PASSAGE for i in self.intentions.active)
        for kind in (IntentionKind.ROUTE_NOT_ALLOWED, IntentionKind.NARROW_PASSAGE):
            if kind is IntentionKind.NARROW_PASSAGE and passage:
                continue  # in force already: the hypothesis is "no change"
            candidate, others, _ = self.intentions.candidate(kind, t, cx, cy)
            if candidate is None:
                continue
            env_h = apply_intentions((*others, candidate), nav.goal)
            try:
                field_ = nav.hypothesis_field(env_h)
                route = field_.route(cx, cy)
            except PlanningError:
                continue
            target = nav.waypoint_of(route, field_, cx, cy, nav.sight_of(field_))
            options[kind.value] = (env_h, target)
        directions: list[XY | None] = []
        projections = []
        for name in HYPOTHESES:
            if name not in options:
                directions.append(None)
                continue
            env_h, target = options[name]
            proj = self.projector.at_rest(name, pose, env_h, target)
            projections.append(proj)
            end = proj.end
            d = (end[0] - cx, end[1] - cy) if end is not None else (0.0, 0.0)
            if name == IntentionKind.NARROW_PASSAGE.value or math.hypot(*d) < 0.05:
                # the way to its waypoint: a narrow passage's rollout turns the bar in line
                # first, and frame C swings behind the robot as it does, whatever the way
                # ahead (nor does a rollout that hardly moves say where it goes)
                d = (target[0] - cx, target[1] - cy)
            directions.append(d)
        return directions, tuple(projections)
