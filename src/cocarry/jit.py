"""Compiled twins of plain functions, with the same bits (the extra ``fast``).

:func:`compile_family` hands a few plain functions to numba, compiled together: inside the
family each calls the others' compiled twins, and ``math`` is a stand-in module whose
functions are the C library's, as CPython's ``math`` calls them, except ``hypot``.
CPython computes ``hypot`` itself (scaled by a power of two, squares split exactly and
summed with compensation, one correction of the square root), while numba calls the C
library's, which differs in the last bit for about 1 in 200 arguments. :func:`hypot` is
CPython's computation written out, so a compiled twin returns exactly what the plain
function returns; the family is only compiled after a check of it against
``math.hypot`` on this interpreter (:func:`hypot_matches`).

Numba is imported on first use (it costs 0.4 s), and nothing here is needed without it:
:func:`compile_family` then returns ``None`` and callers run the plain functions.
"""

from __future__ import annotations

import contextlib
import gc
import math
import sys
import types
from collections.abc import Callable, Sequence

import numpy as np

ENABLED = True  # tests turn the compiled paths off to run the plain source
_exact: list = []  # the stand-in for math inside compiled code, made on first use
_plain: list = []  # the compiled as_tuple, made on first use

_VELTKAMP = 134217729.0  # 2**27 + 1: splits a double into two 26-bit halves
_DBL_MIN = 2.2250738585072014e-308
_NEW_HYPOT = sys.version_info >= (3, 12)  # CPython 3.12 changed how the error terms add up


def _split(x: float) -> tuple[float, float]:
    """Dekker's exact split: ``hi + lo == x`` with ``hi`` holding the upper 26 bits."""
    t = x * _VELTKAMP
    hi = t - (t - x)
    return hi, x - hi


def hypot(x: float, y: float) -> float:  # pragma: no cover - also compiled
    """``math.hypot(x, y)`` as CPython computes it (3.11 and 3.12+), to the last bit."""
    x = abs(x)
    y = abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    big = x if x > y else y
    if big == 0.0:
        return big
    _, e = math.frexp(big)
    after = 1.0
    if e < -1023 and _NEW_HYPOT:  # subnormal: 2**-e would overflow, so scale up first
        x, y, big, after = x / _DBL_MIN, y / _DBL_MIN, big / _DBL_MIN, _DBL_MIN
        _, e = math.frexp(big)
    if e < -1023:  # (before 3.12) subnormal: divided by the largest instead
        csum, frac = 1.0, 0.0
        for v in (x, y):
            q = (v / big) * (v / big)
            old = csum
            csum += q
            frac += (old - csum) + q
        return big * math.sqrt(csum - 1.0 + frac)
    scale = math.ldexp(1.0, -e)
    csum, f1, f2, f3 = 1.0, 0.0, 0.0, 0.0
    for v in (x * scale, y * scale):
        hi, lo = _split(v)
        if _NEW_HYPOT:  # the exact square as (hi, lo), then one compensated add
            sq = v * v
            sq_lo = ((hi * hi - sq) + 2.0 * hi * lo) + lo * lo
            s = csum + sq
            f1 += sq_lo
            f2 += (csum - s) + sq
            csum = s
        else:  # hi², 2·hi·lo and lo² each added with compensation
            q = hi * hi
            old, csum = csum, csum + hi * hi
            f1 += (old - csum) + q
            q = 2.0 * hi * lo
            old, csum = csum, csum + q
            f2 += (old - csum) + q
            f3 += lo * lo
    h = math.sqrt(csum - 1.0 + (f1 + f2 + f3))
    hi, lo = _split(h)
    if _NEW_HYPOT:
        sq = -h * h
        sq_lo = ((-hi * hi - sq) - 2.0 * hi * lo) - lo * lo
        s = csum + sq
        f1 += sq_lo
        f2 += (csum - s) + sq
        csum = s
    else:
        q = -hi * hi
        old, csum = csum, csum + q
        f1 += (old - csum) + q
        q = -2.0 * hi * lo
        old, csum = csum, csum + q
        f2 += (old - csum) + q
        q = -lo * lo
        old, csum = csum, csum + q
        f3 += (old - csum) + q
    x = csum - 1.0 + (f1 + f2 + f3)
    h = (h + x / (2.0 * h)) / scale
    return after * h if _NEW_HYPOT else h


def as_tuple(value):
    """``value`` itself; in compiled code, a named tuple (nested ones too) as the plain
    tuple of the same fields, so that it crosses back into Python at a tuple's cost.

    numba returns a named tuple to Python through the class's own constructor, a Python
    call per named tuple (3 µs for the tick's result against 0.8 µs as a plain tuple,
    measured); the fields' bits are the same. The caller names the tuple again
    (``tuple.__new__(cls, values)``, 0.1 µs)."""
    return value


def one_row(value: tuple) -> np.ndarray:
    """A named tuple of numbers (nested ones, and plain tuples of floats, too) as a
    one-row structured array with the same field names, for compiled code: ``row[0]``
    reads as the named tuple does (``row[0].force.d_max``), to the same bits.

    A large block of constants crosses into compiled code four times cheaper so: numba
    takes an array apart as one pointer, a named tuple field by field (0.18 against
    0.75 µs for the tick's 49 numbers, measured)."""
    row = np.zeros(1, dtype=_dtype_of(value))
    row[0] = _plain_values(value)
    return row


def _dtype_of(value: object) -> np.dtype | tuple:
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):
        return np.dtype(
            [(name, _dtype_of(v)) for name, v in zip(value._fields, value, strict=True)],
            align=True,
        )
    if isinstance(value, tuple):  # a plain tuple of floats: a nested array
        if not all(type(v) is float for v in value):
            raise TypeError(f"a plain tuple in a one-row record must hold floats: {value!r}")
        return ("f8", (len(value),))
    if type(value) is bool:
        return np.dtype("?")
    if type(value) is int:
        return np.dtype("i8")
    if type(value) is float:
        return np.dtype("f8")
    raise TypeError(f"cannot put {type(value).__name__} in a one-row record")


def _plain_values(value: object) -> object:
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):
        return tuple(_plain_values(v) for v in value)
    return value


def _as_tuple_intrinsic():
    """The compiled :func:`as_tuple`: the same value, typed as plain tuples (a named
    tuple has the plain tuple's layout, so nothing is copied)."""
    from numba import types
    from numba.extending import intrinsic

    def plain(t):
        if isinstance(t, types.BaseTuple):
            return types.Tuple([plain(x) for x in t.types])
        return t

    @intrinsic
    def as_tuple_(typingctx, value):
        def codegen(context, builder, signature, args):
            source = context.get_value_type(signature.args[0])
            target = context.get_value_type(signature.return_type)
            assert str(source) == str(target), (source, target)
            return args[0]

        return plain(value)(value), codegen

    return as_tuple_


NO_BLAS_PROBE = "COCARRY_NO_BLAS_PROBE"  # set by cocarry's own processes (and inherited)


def skip_blas_probe() -> None:
    """Ask that numba, once imported (:func:`import_numba`), be told that no BLAS is at hand,
    so that it does not import scipy.linalg to look (0.3 s of every process's start).
    cocarry's compiled code uses no linear algebra. Only cocarry's own processes ask (the
    command line, and its workers by inheriting the request): in a user's program that
    imports cocarry, numba's ``np.dot`` keeps working."""
    import os

    os.environ[NO_BLAS_PROBE] = "1"


SAY_COMPILE = "COCARRY_SAY_COMPILE"  # the pid of the process that says when it compiles


def import_numba():
    """``numba``, imported as :func:`skip_blas_probe` asked; ImportError without it. In
    the process named by ``COCARRY_SAY_COMPILE`` (the command line), the first compile,
    which the cache then spares every later run, is said on stderr: it takes minutes."""
    import os

    numba = _import_numba()
    if os.environ.get(SAY_COMPILE) == str(os.getpid()) and not _compiling:
        from numba.core import event

        class SayCompile(event.Listener):
            def on_start(self, e) -> None:
                if not _compiling["said"]:
                    _compiling["said"] = True
                    sys.stderr.write(
                        "cocarry: compiling the fast kernels for this machine, once (a "
                        "minute or two; later runs load them in about a second)\n"
                    )

            def on_end(self, e) -> None:
                pass

        _compiling["said"] = False
        event.register("numba:compile", SayCompile())
    return numba


_compiling: dict[str, bool] = {}  # set once the listener is in: whether it has spoken


def _import_numba():
    import importlib
    import os

    if os.environ.get(NO_BLAS_PROBE) != "1" or "numba.np.arraymath" in sys.modules:
        return importlib.import_module("numba")
    if "scipy.linalg" in sys.modules:  # there anyway: the probe is free
        return importlib.import_module("numba")
    probe = "scipy.linalg.cython_blas"
    sys.modules[probe] = None  # type: ignore[assignment]  # importing it now fails at once
    try:
        importlib.import_module("numba.np.arraymath")  # where numba probes, once
    finally:
        if sys.modules.get(probe, 0) is None:
            del sys.modules[probe]
    return importlib.import_module("numba")


def hypot_matches(twin: Callable[[float, float], float], n: int = 20000) -> bool:
    """True when ``twin`` equals ``math.hypot`` bit for bit on ``n`` varied arguments."""
    rng = np.random.default_rng(20261216)
    xs = rng.standard_normal(n) * 10.0 ** rng.integers(-8, 8, n)
    ys = xs * 10.0 ** rng.uniform(-12, 0.5, n) * rng.choice([-1.0, 1.0], n)
    pairs = [*zip(xs.tolist(), ys.tolist(), strict=True), (3.0, 4.0), (0.0, -0.0), (5e-324, 1e-310)]
    return all(twin(a, b) == math.hypot(a, b) for a, b in pairs)


def compile_family(
    functions: Sequence[Callable], replace: dict[str, Callable] | None = None
) -> types.SimpleNamespace | None:
    """Numba twins of ``functions``, by name, or ``None`` without numba (or when off).

    Every cocarry function they call is compiled with them, and inside the family
    ``math`` has the exact :func:`hypot`. ``replace`` maps a global name to the plain
    function to compile in place of the one the modules define: a helper that calls a
    method can be swapped for its twin over arrays. Compiled code is kept on disk
    (see :func:`_stamp`), and compiled again when any of the family's source files changes.
    """
    if not ENABLED:
        return None
    try:
        njit = import_numba().njit
    except ImportError:  # pragma: no cover - exercised where numba is absent
        return None
    swaps = replace or {}
    members = _members([hypot, _split, *functions], swaps)
    stamps = _stamp(members)
    jit = njit(cache=stamps is not None, error_model="python")
    if not _exact:  # one stand-in for math per process, checked once
        exact = types.ModuleType("cocarry_exact_math")  # math, with CPython's hypot below
        for name in dir(math):
            if not name.startswith("_"):
                setattr(exact, name, getattr(math, name))
        split = jit(_rebound(_split, _split.__globals__, stamps))
        exact.hypot = jit(_rebound(hypot, dict(hypot.__globals__, _split=split), stamps))
        _exact.append(exact if hypot_matches(exact.hypot) else None)
    exact = _exact[0]
    if exact is None:  # pragma: no cover - a CPython we do not know
        return None
    twins: dict[Callable, Callable] = {}

    def twin(plain: Callable) -> Callable:
        if plain not in twins:
            glob = dict(plain.__globals__, math=exact)
            if glob.get("as_tuple") is as_tuple:
                if not _plain:
                    _plain.append(_as_tuple_intrinsic())
                glob["as_tuple"] = _plain[0]
            for name, callee in _callees(plain, swaps):
                glob[name] = twin(callee)
            twins[plain] = jit(_rebound(plain, glob, stamps))
        return twins[plain]

    return types.SimpleNamespace(**{f.__name__: twin(f) for f in functions})


@contextlib.contextmanager
def compiled_only(wanted: bool):
    """Within it, the compiled paths run only if ``wanted`` (and :data:`ENABLED` was on);
    :data:`ENABLED` is as before afterwards."""
    global ENABLED
    previous = ENABLED
    ENABLED = previous and wanted
    try:
        yield
    finally:
        ENABLED = previous


def fixed(twin: Callable, example: Sequence[object]) -> Callable:
    """``twin`` (a compiled function) for the types of the arguments ``example``, as a
    function that skips numba's dispatch.

    On every call numba types each argument before it picks the machine code, tuples in
    Python: for the tick's functions that is about 1.5 µs a call, more than some of them
    compute. Every call of the result must pass arguments of ``example``'s types (a float
    where the example had an int would be cut to an int), so make the example of the
    types the real calls have. ``twin`` itself where numba offers no entry point.
    """
    key = _kind(tuple(example))
    if key is not None and (twin, key) in _entries:
        return _entries[twin, key]
    try:
        from numba import typeof

        entry = twin.compile(tuple(typeof(a) for a in example))  # type: ignore[attr-defined]
    except Exception:  # pragma: no cover - a numba without the entry point
        return twin
    fast = entry if callable(entry) else twin
    if key is not None:
        _entries[twin, key] = fast
    return fast


_entries: dict[tuple[Callable, object], Callable] = {}  # fixed()'s, by twin and kinds


def _kind(value: object) -> object:
    """What numba's type of ``value`` depends on, for the values the tick passes (floats,
    ints, bools, arrays and tuples of them), or None for anything else. numba's own
    ``typeof`` takes a few milliseconds for a tick's arguments; this takes microseconds,
    so each episode's :func:`fixed` finds the entry point of the first."""
    kind = type(value)
    if kind is tuple:
        inner = tuple(_kind(v) for v in value)  # type: ignore[attr-defined]
        return None if None in inner else inner
    if isinstance(value, tuple) and hasattr(kind, "_fields"):  # a named tuple
        inner = tuple(_kind(v) for v in value)  # type: ignore[attr-defined]
        return None if None in inner else (kind, inner)
    if kind is float or kind is bool:
        return kind
    if kind is int:
        return kind, value.bit_length() < 63  # type: ignore[attr-defined]
    if kind is np.ndarray:
        a: np.ndarray = value  # type: ignore[assignment]
        f = a.flags
        return a.dtype, a.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned
    return None


def settle() -> None:
    """Leave everything alive now out of the garbage collector's full passes, once per
    process (:func:`gc.freeze`, after a :func:`gc.collect`).

    numba and LLVM hold some 130 000 objects that live as long as the process, and each
    full collection walks every one of them: about 50 ms here, one in every few
    episodes, which is a tick's worth of time spread over each. The processes that run
    episodes call this after their first (the episode workers, the bench), and the
    real-time loops before their first tick (the live bridge, the rig, ``play``): there
    one collection is a stall of some 100 ms inside the loop (the rig's, mid-episode, let
    the bridge see its wrench go stale). What stays
    alive is never collected afterwards, so call it when the process holds only what it
    keeps; later garbage is collected as usual. (Whether it was done is kept in a flag:
    ``gc.get_freeze_count`` walks every frozen object, 8 ms a call here.)
    """
    if _settled:
        return
    if gc.get_freeze_count() == 0:
        gc.collect()
        gc.freeze()
    _settled.append(True)


_settled: list[bool] = []  # non-empty once settle() has run in this process


def _callees(plain: Callable, swaps: dict[str, Callable]) -> list[tuple[str, Callable]]:
    """The globals of ``plain`` that the family compiles too: cocarry's functions, and
    whatever ``swaps`` puts in their place."""
    out = []
    for name in plain.__code__.co_names:
        callee = swaps.get(name, plain.__globals__.get(name))
        if callee is as_tuple:
            continue  # an intrinsic in compiled code (see compile_family)
        if callee is not plain and (name in swaps or _ours(callee)):
            out.append((name, callee))
    return out


def _members(roots: Sequence[Callable], swaps: dict[str, Callable]) -> list[Callable]:
    seen: dict[Callable, None] = {}
    todo = list(roots)
    while todo:
        f = todo.pop()
        if f not in seen:
            seen[f] = None
            todo.extend(callee for _, callee in _callees(f, swaps))
    return list(seen)


def _ours(f: object) -> bool:
    return isinstance(f, types.FunctionType) and f.__module__.startswith("cocarry.")


def _stamp(members: Sequence[Callable]) -> dict[str, str] | None:
    """Stand-ins for the family's source files, for numba's cache, by original path.

    Numba compiles a cached function again when the file its code names changes, but not
    when a function it calls changes. So each twin names a copy of its own source file
    (same lines, so numba's messages point at the right one) with a hash of all the
    family's sources appended: a change anywhere in the family changes every copy.
    ``None`` (no cache) when no cache folder can be written.
    """
    import hashlib
    import os
    from pathlib import Path

    files = sorted({f.__code__.co_filename for f in members})
    texts = {name: Path(name).read_text() for name in files}
    digest = hashlib.sha256("\0".join(texts[n] for n in files).encode()).hexdigest()
    label = hashlib.sha256(" ".join(f.__qualname__ for f in members).encode()).hexdigest()
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    for root in (Path(__file__).parent / "__pycache__", home / "cocarry"):
        folder = root / "jit" / label[:16]
        stamps = {}
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for k, name in enumerate(files):
                path = folder / f"{Path(name).stem}_{k}.py"
                text = f"{texts[name]}\n# cocarry.jit family {digest}\n"
                if not path.exists() or path.read_text() != text:
                    part = path.with_suffix(f".{os.getpid()}.part")
                    part.write_text(text)
                    os.replace(part, path)  # whole, for processes compiling at once
                stamps[name] = str(path)
        except OSError:
            continue
        return stamps
    return None


def _rebound(f: Callable, glob: dict, stamps: dict[str, str] | None = None) -> Callable:
    """``f`` with the globals ``glob``, its code naming its file's stand-in in ``stamps``."""
    code = f.__code__
    if stamps is not None:
        code = code.replace(co_filename=stamps[code.co_filename])
    g = types.FunctionType(code, glob, f.__name__, f.__defaults__, f.__closure__)
    g.__qualname__ = f"{f.__module__}.{f.__qualname__}"  # unique in the one cache folder
    g.__module__ = f.__module__
    return g
