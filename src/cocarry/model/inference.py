"""Inference of the explicit intention the person does not press (beyond the paper).

At each update the robot weighs four hypotheses about what the person wants:
``none`` (the current plan), ``route_not_allowed`` (the plan with a virtual obstacle
on the route ahead, as the button would place it), ``narrow_passage`` (in line through
the nearest passage ahead, as the button would do) and ``take_control`` (the person
wants to lead somewhere none of the options goes).

**Person model.** A person who wants the pair to move along direction ``d`` (the
direction in which that hypothesis' projection takes frame C) pulls to correct the
pair's velocity towards it — the velocity-tracking impedance model of a human arm:
the expected force points along ``u = d + (v_want·d - v_pair) / v_want`` (along ``d``
when the pair is at rest; turned further away from the current motion when the pair
goes elsewhere). The direction of the observed force ``f`` is von Mises distributed
about ``u`` with a concentration that grows with the force's strength,
``κ_eff = κ · clip((|f| - f_floor) / (f_full - f_floor), 0, 1)``: a weak push (noise,
a gentle push along) says nothing, a firm pull says much. ``take_control`` has no
preferred direction: the uniform density. So the log likelihoods are
``κ_eff cos(angle(f, u_h)) - log I0(κ_eff)`` for the directed hypotheses and ``0``
for ``take_control``; a hypothesis that cannot be formed now (no passage ahead, the goal
too close for a virtual obstacle) has likelihood 0.

**Belief.** A discrete Bayes filter (an HMM forward step) over the hypotheses, one step
per ``period_s`` with the mean force over that period (each sample counted once): first
the sticky transition — stay with probability ``stay``, else move uniformly to another
hypothesis — then the likelihood. ``stay`` is the prior that intentions persist; it
also bounds how sure the filter can get of a hypothesis the evidence has left.

**Acting.** A hypothesis in ``adopt`` whose belief stays at or above ``threshold`` for
``dwell_s`` is adopted exactly as if its button had been pressed (same virtual obstacle
or sub-goal, same validity), marked inferred; the belief then starts again from the
prior, and nothing more is adopted for ``refractory_s``. A button press resets the
belief the same way and always wins. ``take_control`` is scored but not adopted by
default: handing the lead to the person is a safety decision left to the button, and a
steady pull the maps' options do not explain is also what an adversary does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from cocarry.params import HYPOTHESES, InferenceParams

XY = tuple[float, float]


def prior(params: InferenceParams) -> tuple[float, ...]:
    """The belief with no evidence: ``prior_none`` on none, the rest shared equally."""
    rest = (1.0 - params.prior_none) / (len(HYPOTHESES) - 1)
    return (params.prior_none,) + (rest,) * (len(HYPOTHESES) - 1)


def log_i0(x: float) -> float:
    """log of the modified Bessel function I0 (series; exact enough for 0 <= x <= 50)."""
    term = total = 1.0
    q = x * x / 4.0
    for k in range(1, 200):
        term *= q / (k * k)
        total += term
        if term < 1e-17 * total:
            break
    return math.log(total)


def expected_direction(d: XY, v_pair: XY, wanted_speed: float) -> XY | None:
    """The unit direction a person wanting to move along ``d`` pulls in (module doc)."""
    n = math.hypot(*d)
    if n < 1e-9:
        return None
    dx, dy = d[0] / n, d[1] / n
    ux = dx + (wanted_speed * dx - v_pair[0]) / wanted_speed
    uy = dy + (wanted_speed * dy - v_pair[1]) / wanted_speed
    m = math.hypot(ux, uy)
    return (ux / m, uy / m) if m > 1e-9 else (dx, dy)


def log_likelihoods(
    force: XY, directions: Sequence[XY | None], params: InferenceParams
) -> tuple[float, ...]:
    """Per hypothesis (order of ``HYPOTHESES``), the log likelihood of the mean force.

    ``directions`` gives each hypothesis' expected pull direction (None: the hypothesis
    cannot be formed now); the last hypothesis, take control, is the uniform density
    whatever its entry says.
    """
    magnitude = math.hypot(*force)
    span = params.force_full_N - params.force_floor_N
    strength = min(1.0, max(0.0, (magnitude - params.force_floor_N) / span))
    k = params.kappa * strength
    norm = log_i0(k)
    out = []
    for name, u in zip(HYPOTHESES, directions, strict=True):
        if name == "take_control":
            out.append(0.0)
        elif u is None:
            out.append(-math.inf)
        elif k == 0.0:
            out.append(0.0)
        else:
            cos = (force[0] * u[0] + force[1] * u[1]) / magnitude
            out.append(k * cos - norm)
    return tuple(out)


def update_belief(
    belief: Sequence[float], loglik: Sequence[float], stay: float
) -> tuple[float, ...]:
    """One step of the Bayes filter: the sticky transition, then the likelihood."""
    n = len(belief)
    move = (1.0 - stay) / (n - 1)
    predicted = [stay * b + move * (1.0 - b) for b in belief]
    top = max(loglik)
    if top == -math.inf:
        return tuple(predicted)
    weights = [
        p * math.exp(ll - top) if ll > -math.inf else 0.0
        for p, ll in zip(predicted, loglik, strict=True)
    ]
    total = sum(weights)
    return tuple(w / total for w in weights)


@dataclass
class BeliefTracker:
    """The belief over time: accumulates the force, updates each period, says when to act."""

    params: InferenceParams
    belief: tuple[float, ...] = ()
    _sum: list[float] = field(default_factory=lambda: [0.0, 0.0])
    _count: int = 0
    _next_update: float = -math.inf
    _above_since: float | None = None
    _leader: str = "none"
    _quiet_until: float = -math.inf

    def __post_init__(self) -> None:
        if not self.belief:
            self.belief = prior(self.params)

    def reset(self, t: float) -> None:
        """Back to the prior (after an adoption or a press), and quiet for a while."""
        self.belief = prior(self.params)
        self._sum = [0.0, 0.0]
        self._count = 0
        self._above_since = None
        self._leader = "none"
        self._quiet_until = t + self.params.refractory_s

    def observe(self, force_map: XY) -> None:
        self._sum[0] += force_map[0]
        self._sum[1] += force_map[1]
        self._count += 1

    def due(self, t: float) -> bool:
        return t >= self._next_update

    def update(self, t: float, directions: Sequence[XY | None]) -> tuple[float, ...]:
        """Fold in the mean force since the last update under these expected directions."""
        n = max(1, self._count)
        mean = (self._sum[0] / n, self._sum[1] / n)
        self._sum = [0.0, 0.0]
        self._count = 0
        self._next_update = t + self.params.period_s - 1e-9
        self.belief = update_belief(
            self.belief, log_likelihoods(mean, directions, self.params), self.params.stay
        )
        return self.belief

    def ready(self, t: float) -> str | None:
        """The hypothesis to adopt now, if one has been sure enough for long enough."""
        p = self.params
        best = max(range(len(HYPOTHESES)), key=lambda i: self.belief[i])
        name = HYPOTHESES[best]
        if name == "none" or name not in p.adopt or self.belief[best] < p.threshold:
            self._above_since = None
            self._leader = name
            return None
        if self._leader != name or self._above_since is None:
            self._leader = name
            self._above_since = t
        if t - self._above_since + 1e-9 >= p.dwell_s and t >= self._quiet_until:
            return name
        return None
