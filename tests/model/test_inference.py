"""The belief over unpressed intentions: hand-derived numbers and hand-made force histories."""

import math

import numpy as np
import pytest

from cocarry.errors import ParameterError
from cocarry.model.inference import (
    HYPOTHESES,
    BeliefTracker,
    expected_direction,
    log_i0,
    log_likelihoods,
    prior,
    update_belief,
)
from cocarry.params import InferenceParams

P = InferenceParams(enabled=True)


def test_log_i0_matches_the_bessel_values():
    assert log_i0(0.0) == 0.0
    assert log_i0(1.0) == pytest.approx(math.log(1.2660658777520082), rel=1e-12)
    assert log_i0(3.0) == pytest.approx(math.log(4.880792585865024), rel=1e-12)


def test_expected_direction_at_rest_and_when_the_pair_goes_elsewhere():
    assert expected_direction((2.0, 0.0), (0.0, 0.0), 0.3) == pytest.approx((1.0, 0.0))
    # moving along d at the wanted speed: no correction, still along d
    assert expected_direction((0.0, 1.0), (0.0, 0.3), 0.3) == pytest.approx((0.0, 1.0))
    # moving across d at the wanted speed: u = d + (0.3 d - v)/0.3 = (2, -1)/sqrt(5)
    u = expected_direction((1.0, 0.0), (0.0, 0.3), 0.3)
    assert u == pytest.approx((2 / math.sqrt(5), -1 / math.sqrt(5)))
    assert expected_direction((0.0, 0.0), (0.1, 0.0), 0.3) is None


def test_log_likelihoods_by_hand():
    dirs = [(1.0, 0.0), (0.0, 1.0), None, (1.0, 0.0)]
    # 30 N along +x: full strength, kappa 3: 3 cos - log I0(3)
    ll = log_likelihoods((30.0, 0.0), dirs, P)
    norm = math.log(4.880792585865024)
    assert ll[0] == pytest.approx(3.0 - norm)
    assert ll[1] == pytest.approx(0.0 - norm)
    assert ll[2] == -math.inf  # cannot be formed now
    assert ll[3] == 0.0  # take control: the uniform density
    # 19 N: half strength between the 8 N floor and the 30 N full force
    ll = log_likelihoods((0.0, -19.0), dirs, P)
    assert ll[1] == pytest.approx(-1.5 - log_i0(1.5))
    # below the floor nothing is learnt
    assert log_likelihoods((5.0, 0.0), dirs, P) == (0.0, 0.0, -math.inf, 0.0)


def test_update_belief_by_hand():
    b = update_belief((0.97, 0.01, 0.01, 0.01), (0.0, math.log(2.0), -math.inf, 0.0), 0.97)
    # predicted: 0.97*0.97 + 0.01*0.03 = 0.9412 and 0.97*0.01 + 0.01*0.99 = 0.0196
    assert b == pytest.approx((0.9412, 0.0392, 0.0, 0.0196))
    assert sum(b) == pytest.approx(1.0)


def _run(forces, directions, params=P, dt=0.01):
    """Feed a force history (one per tick) to a tracker; beliefs per update, first adoption."""
    tracker = BeliefTracker(params)
    beliefs, adopted = [], None
    for k, f in enumerate(forces):
        t = k * dt
        tracker.observe(f)
        if tracker.due(t):
            beliefs.append(tracker.update(t, directions))
        kind = tracker.ready(t)
        if kind is not None and adopted is None:
            adopted = (t, kind)
    return beliefs, adopted


# the route goes +x; the way round the virtual obstacle turns back (the only other way)
BACK = [(1.0, 0.0), (-0.94, 0.34), None, None]


def test_a_steady_pull_back_converges_to_route_not_allowed():
    beliefs, adopted = _run([(-40.0, 5.0)] * 400, BACK)
    assert beliefs[-1][HYPOTHESES.index("route_not_allowed")] > 0.95
    assert adopted is not None and adopted[1] == "route_not_allowed"
    assert 0.6 <= adopted[0] <= 2.5  # after a few updates and the dwell


def test_a_steady_push_along_the_route_stays_on_none():
    beliefs, adopted = _run([(40.0, 0.0)] * 2000, BACK)
    assert adopted is None
    assert min(b[0] for b in beliefs) > 0.95


@pytest.mark.parametrize("seed", range(5))
def test_noise_alone_never_crosses_the_threshold(seed):
    rng = np.random.default_rng(seed)
    forces = [tuple(f) for f in rng.normal(0.0, 3.0, (6000, 2))]  # 60 s of sensor-like noise
    beliefs, adopted = _run(forces, [(1.0, 0.0), (0.0, 1.0), (0.0, -1.0), None])
    assert adopted is None
    assert max(max(b[1:]) for b in beliefs) < P.threshold


def test_a_pull_the_options_do_not_explain_goes_to_take_control_which_is_not_adopted():
    # the adversary: straight back while the alternative also goes forward
    beliefs, adopted = _run([(-30.0, 0.0)] * 1000, [(1.0, 0.0), (0.9, 0.44), None, None])
    assert HYPOTHESES[int(np.argmax(beliefs[-1]))] == "take_control"
    assert adopted is None


def test_after_an_adoption_the_tracker_is_quiet_for_the_refractory_time():
    tracker = BeliefTracker(P)
    tracker.belief = (0.02, 0.95, 0.02, 0.01)
    assert tracker.ready(1.0) is None  # the dwell starts
    assert tracker.ready(1.0 + P.dwell_s) == "route_not_allowed"
    tracker.reset(2.0)
    assert tracker.belief == prior(P)
    tracker.belief = (0.02, 0.95, 0.02, 0.01)
    tracker.ready(2.0)
    assert tracker.ready(2.0 + P.dwell_s) is None  # quiet until 5.0
    assert tracker.ready(5.0) == "route_not_allowed"


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"adopt": ("nowhere",)}, "unknown hypothesis 'nowhere'"),
        ({"adopt": ("none",)}, "unknown hypothesis 'none'"),
        ({"threshold": 1.0}, "threshold must be in (0, 1)"),
        ({"force_full_N": 5.0}, "force_full_N must exceed"),
        ({"period_s": 0.0}, "period_s must be > 0"),
        ({"kappa": math.nan}, "kappa must be > 0"),
    ],
)
def test_bad_inference_parameters_are_refused(changes, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        InferenceParams(**changes)
