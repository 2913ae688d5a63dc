"""The shape of the code a newcomer changes: no long positional signatures, no long
unnamed returns, small modules, a small cycle object, events matched by kind."""

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).parent.parent / "src" / "cocarry"
MODULES = sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)
# row builders, paired with their column names (ROW_KEYS, TRACE_COLUMNS)
ROW_BUILDERS = {("info.py", "row_values"), ("episode.py", "_world_values")}


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"))


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node


def _is_cli_verb(node: ast.FunctionDef) -> bool:
    return any(
        isinstance(d, ast.Call) and isinstance(d.func, ast.Attribute) and d.func.attr == "command"
        for d in node.decorator_list
    )


def _positional(node: ast.FunctionDef) -> int:
    names = [a.arg for a in node.args.posonlyargs + node.args.args]
    return len(names) - (1 if names and names[0] in ("self", "cls") else 0)


def test_the_checks_see_the_whole_package():
    assert len(MODULES) > 80
    assert any(p.name == "tick.py" for p in MODULES)


def test_no_function_takes_more_than_ten_positional_parameters():
    long = [
        f"{path.relative_to(SRC)}:{node.lineno} {node.name} ({_positional(node)})"
        for path in MODULES
        for node in _functions(_tree(path))
        if _positional(node) > 10 and not _is_cli_verb(node)
    ]
    assert long == []


def test_no_function_returns_more_than_eight_unnamed_values():
    long = []
    for path in MODULES:
        for node in _functions(_tree(path)):
            if (path.name, node.name) in ROW_BUILDERS:
                continue
            for sub in ast.walk(node):
                if isinstance(sub, ast.Return) and isinstance(sub.value, ast.Tuple):
                    starred = any(isinstance(e, ast.Starred) for e in sub.value.elts)
                    if starred or len(sub.value.elts) > 8:
                        long.append(f"{path.relative_to(SRC)}:{sub.lineno} {node.name}")
    assert long == []


def test_no_module_is_over_five_hundred_lines():
    long = {
        str(p.relative_to(SRC)): n
        for p in MODULES
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > 500
    }
    assert long == {}


def test_the_cycle_object_is_small_and_its_step_reads_as_the_cycle():
    tree = _tree(SRC / "cycle" / "pia.py")
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "PIACycle")
    methods = [n.name for n in cls.body if isinstance(n, ast.FunctionDef)]
    attributes = {
        n.attr
        for n in ast.walk(cls)
        if isinstance(n, ast.Attribute)
        and isinstance(n.ctx, ast.Store)
        and isinstance(n.value, ast.Name)
        and n.value.id == "self"
    }
    assert len(methods) + len(attributes) <= 20, (methods, sorted(attributes))
    assert cls.end_lineno - cls.lineno + 1 <= 300
    step = next(n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == "step")
    assert step.end_lineno - step.lineno + 1 <= 60
    # the steps of the module docstring, in their order
    source = ast.get_source_segment((SRC / "cycle" / "pia.py").read_text(), step)
    marks = [source.index(m) for m in ("# 1. guards", "# 2. intention", "# 3. planning", "# 4-6.")]
    assert marks == sorted(marks)


@pytest.mark.parametrize(
    "pattern",
    [
        r"""["'][a-z_ ]+["'] in (info\.)?events""",  # "replanned" in events
        r"""\["text"\]\.startswith""",  # e["text"].startswith("accepted")
        r"""\.startswith\(\s*\(?["'](accepted|rejected|inferred|saw sign)""",
    ],
)
def test_no_event_is_matched_by_its_text(pattern):
    found = [
        f"{p.relative_to(SRC)}:{i}"
        for p in MODULES
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if re.search(pattern, line)
    ]
    assert found == []


def test_the_pack_and_unpack_of_the_tick_are_gone():
    names = {node.name for path in MODULES for node in _functions(_tree(path))}
    assert not {"pack", "unpack"} & names
