"""The shape of the code a newcomer changes: no long positional signatures, no long
unnamed returns, small modules, a small cycle object, events matched by kind."""

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).parent.parent / "src" / "cocarry"
MODULES = sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)
# row builders, paired with their column names (ROW_KEYS, TRACE_COLUMNS)
ROW_BUILDERS = {("info.py", "row_values"), ("loop.py", "_world_values")}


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


def _imports(path: Path) -> set[str]:
    """The cocarry modules ``path`` imports, anywhere in it (a function's own imports too):
    ``from package import module`` imports the module, ``from module import name`` the
    module."""
    found = set()
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("cocarry"):
                for a in node.names:
                    inner = f"{node.module}.{a.name}"
                    found.add(inner if inner in _MODULE_NAMES else node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("cocarry"))
    return found


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


_MODULE_NAMES = {_module_name(p) for p in MODULES}


def test_no_two_modules_import_each_other_round_a_circle():
    names = {_module_name(p): p for p in MODULES}
    graph = {
        name: sorted(m for m in _imports(path) if m in names and m != name)
        for name, path in names.items()
    }
    # a package's __init__ that exports its modules' names lazily imports nothing
    circles, state = [], {}

    def visit(name: str, path: list[str]) -> None:
        state[name] = "open"
        for nxt in graph[name]:
            if state.get(nxt) == "open":
                circles.append(" -> ".join([*path[path.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[name] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    assert circles == []


def test_the_experiments_rooms_stay_small_and_go_one_way():
    rooms = SRC / "experiments"
    for folder in [rooms, *(p for p in rooms.iterdir() if p.is_dir() and p.name != "__pycache__")]:
        modules = list(folder.glob("*.py"))
        assert len(modules) <= 10, folder
        for path in modules:
            lines = path.read_text(encoding="utf-8").count("\n")
            assert lines <= 350, f"{path.relative_to(SRC)}: {lines} lines"
    episode = [p for p in (rooms / "episode").glob("*.py")]
    for path in episode:  # the episode never imports a batch, a report or a figure
        assert not any(
            m.startswith(("cocarry.experiments.batches", "cocarry.experiments.reports"))
            for m in _imports(path)
        ), path
    for path in (rooms / "reports").glob("*.py"):  # the reports run nothing
        assert not any(m.startswith("cocarry.experiments.batches") for m in _imports(path)), path
