"""The exact hypot and the compiled families of cocarry.jit."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cocarry import jit

finite = st.floats(allow_nan=False, allow_infinity=False)


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or (
        a == b and math.copysign(1, a) == math.copysign(1, b)
    )


def _arguments(n: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(7)
    wide = rng.standard_normal((n, 2)) * 10.0 ** rng.uniform(-320, 300, (n, 2))
    near = rng.uniform(-10, 10, n)
    ratio = near * 10.0 ** rng.uniform(-25, 0, n)  # one much smaller than the other
    special = [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1e-310, 1.7976931348623157e308]
    special += [math.inf, -math.inf, math.nan, 1.0, 3.0, 4.0]
    return [
        *map(tuple, wide.tolist()),
        *zip(near.tolist(), ratio.tolist(), strict=True),
        *((a, b) for a in special for b in special),
    ]


def test_hypot_is_cpythons_to_the_last_bit():
    # C's hypot differs from CPython's for about 1 in 200 of these; ours never may
    args = _arguments(100_000)
    assert all(_same(jit.hypot(a, b), math.hypot(a, b)) for a, b in args)


@given(finite, finite)
def test_hypot_matches_for_any_finite_pair(x, y):
    assert jit.hypot(x, y) == math.hypot(x, y)


def test_hypot_by_hand():
    assert jit.hypot(3.0, -4.0) == 5.0
    assert jit.hypot(0.0, 0.0) == 0.0
    assert jit.hypot(-math.inf, math.nan) == math.inf  # an infinity wins over NaN
    assert math.isnan(jit.hypot(1.0, math.nan))
    assert jit.hypot(1e300, 1e300) == pytest.approx(1.4142135623730951e300, rel=1e-16)


def test_the_check_catches_a_hypot_that_is_off_in_the_last_bit():
    assert jit.hypot_matches(jit.hypot)
    assert not jit.hypot_matches(lambda x, y: math.sqrt(x * x + y * y))


def _family():
    family = jit.compile_family([_norm_of_sum], replace={"_swapped": _swapped_in})
    if family is None:
        pytest.skip("needs the fast extra (numba)")
    return family


def test_a_compiled_family_calls_cpythons_hypot():
    _family()
    twin = jit.compile_family([_norm])._norm
    assert all(_same(twin(a, b), math.hypot(a, b)) for a, b in _arguments(20_000))


def test_a_family_swaps_what_replace_names():
    twin = _family()._norm_of_sum
    assert _norm_of_sum(3.0, 4.0, 1.0) == 6.0  # plain: _swapped adds 1
    assert twin(3.0, 4.0, 1.0) == 7.0  # compiled: _swapped_in adds 2


def test_compile_family_is_off_when_disabled(monkeypatch):
    monkeypatch.setattr(jit, "ENABLED", False)
    assert jit.compile_family([_norm_of_sum]) is None


def _swapped(x: float) -> float:
    return x


def _swapped_in(x: float) -> float:
    return x + 1.0


def _norm(a: float, b: float) -> float:
    return math.hypot(a, b)


def _norm_of_sum(a: float, b: float, k: float) -> float:
    return _swapped(math.hypot(a, b)) + k


def test_a_fixed_twin_skips_the_dispatch_and_computes_the_same():
    twin = _family()._norm_of_sum
    fast = jit.fixed(twin, (1.0, 2.0, 0.5))
    assert fast is not twin  # numba's entry point for (float64, float64, float64)
    args = _arguments(2000)
    assert all(_same(fast(a, b, 0.25), twin(a, b, 0.25)) for a, b in args)
    assert fast(3, 4, 1) == 7.0  # ints are taken as the floats of the example's types


def test_a_fixed_twin_is_made_once_per_kinds_of_arguments():
    twin = _family()._norm_of_sum
    fast = jit.fixed(twin, (1.0, 2.0, 0.5))
    assert jit.fixed(twin, (7.0, -3.0, 2.0)) is fast  # the same types: the same entry
    as_ints = jit.fixed(twin, (1, 2, 1))
    assert as_ints is not fast and as_ints(3, 4, 1) == 7.0
    assert jit.fixed(twin, (1, 2, 1)) is as_ints
    # arrays are told apart by dtype, dimensions and layout, tuples element by element
    c, strided = np.zeros((4, 2)), np.zeros((4, 2))[:, 0]
    assert jit._kind(c) != jit._kind(c.T) != jit._kind(strided)
    assert jit._kind(c) != jit._kind(c.astype(np.float32))
    assert jit._kind((1.0, (True, 2))) == (float, (bool, (int, True)))
    assert jit._kind((1.0, "text")) is None  # not one of the tick's: typed by numba each time


def test_settle_freezes_once_and_later_garbage_is_still_collected():
    import subprocess
    import sys

    code = """
import gc
from cocarry import jit
assert gc.get_freeze_count() == 0
jit.settle()
frozen = gc.get_freeze_count()
assert frozen > 0
jit.settle()  # once per process
assert gc.get_freeze_count() == frozen
a = []; a.append(a); del a  # a cycle made after settling
assert gc.collect() >= 1
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_the_command_lines_numba_skips_the_blas_probe_and_leaves_scipy_importable():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from cocarry import jit\n"
        "jit.skip_blas_probe()\n"
        "assert 'numba' not in sys.modules\n"
        "from cocarry.planning.grid import distance_to_nearest_blocked\n"
        "import numpy as np\n"
        "d = distance_to_nearest_blocked(np.pad(np.ones((3, 4), bool), 1))\n"
        "print('scipy.linalg' in sys.modules, d[2, 2])\n"
        "import scipy.linalg\n"
        "print(scipy.linalg.norm([3.0, 4.0]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "2.0", "5.0"]
