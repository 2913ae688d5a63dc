"""Output files: each written whole, and never over anything this run did not write.

Every folder cocarry writes into keeps a small ledger, ``.cocarry-outputs.json``, of the
files and folders it wrote there (name, size, modification time, and the run that wrote
them). An existing path is replaced only when the ledger says *this run* wrote it and it
has not changed since. Anything else is refused with :class:`OutputRefused`, which the
command line turns into exit 2: a user's file or folder, a device node, a FIFO, a symbolic
link, a file edited after it was written, and an earlier run's results. Commands check
their outputs with :func:`claim_file` / :func:`claim_folder` before the work starts, and
every writer checks again just before it replaces.

A run is one command (:func:`begin_run`); its worker processes inherit it. ``--resume``
continues an earlier run: :func:`adopt` makes that run's unchanged files this run's.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

from cocarry.errors import CocarryError

LEDGER = ".cocarry-outputs.json"
_RUN = "COCARRY_RUN"  # the environment variable naming the run (workers inherit it)


class OutputRefused(CocarryError):
    """An output path holds something cocarry did not write, or cannot be written."""


def begin_run(run: str | None = None) -> str:
    """Start the run ``run`` (a new one when not given): from now on, what this process and
    the workers it starts write is this run's, and only that may be replaced."""
    os.environ[_RUN] = run or f"{os.getpid()}-{time.time_ns()}"
    return os.environ[_RUN]


def current_run() -> str:
    """The run this process belongs to (started on first use)."""
    return os.environ.get(_RUN) or begin_run()


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _ledger(folder: Path) -> dict[str, dict]:
    try:
        data = json.loads((folder / LEDGER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    entries = data.get("entries") if isinstance(data, dict) else None
    return entries if isinstance(entries, dict) else {}


def _file_entry(path: Path) -> dict:
    st = path.lstat()
    return {"kind": "file", "size": st.st_size, "mtime_ns": st.st_mtime_ns}


def _unchanged(entry: dict, path: Path) -> bool:
    """Whether ``path`` is as its ledger ``entry`` says it was written."""
    now = _folder_entry(path) if entry.get("kind") == "folder" else _file_entry(path)
    return {k: v for k, v in entry.items() if k != "run"} == now


def _folder_entry(path: Path) -> dict:
    inside = {}
    for p in sorted(path.rglob("*")):
        if p.is_symlink() or not (p.is_file() or p.is_dir()):
            inside[str(p.relative_to(path))] = -1  # never matches: refuse to remove it
        elif p.is_file():
            inside[str(p.relative_to(path))] = p.lstat().st_size
    return {"kind": "folder", "files": inside}


def _remember(path: Path) -> None:
    """Note in the ledger of ``path``'s folder that this run has just written ``path``."""
    folder = path.parent
    with _locked(folder):
        entries = _ledger(folder)
        entries[path.name] = {
            **(_folder_entry(path) if path.is_dir() else _file_entry(path)),
            "run": current_run(),
        }
        _write_ledger(folder, entries)


def _write_ledger(folder: Path, entries: dict[str, dict]) -> None:
    data = json.dumps({"written_by": "cocarry", "entries": entries}, indent=1) + "\n"
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f"{LEDGER}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(data)
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, folder / LEDGER)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def _locked(folder: Path):
    """Hold ``folder``'s lock while its ledger changes (workers share a folder of bags)."""
    try:
        import fcntl
    except ImportError:  # not on POSIX: one writer at a time is the caller's to keep
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _entry(path: Path) -> dict | None:
    """The ledger entry of ``path`` if it is a file or folder cocarry wrote, unchanged."""
    try:
        st = path.lstat()
    except FileNotFoundError:
        return None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        return None
    entry = _ledger(path.parent).get(path.name)
    if entry is None or entry.get("kind") != ("folder" if stat.S_ISDIR(st.st_mode) else "file"):
        return None
    return entry if _unchanged(entry, path) else None


def is_own(path: Path) -> bool:
    """Whether ``path`` is what this run wrote there, unchanged since."""
    entry = _entry(path)
    return entry is not None and entry.get("run") == current_run()


def adopt(folder: Path) -> int:
    """Make the unchanged files an earlier run wrote under ``folder`` (at any depth) this
    run's, for ``--resume``, which continues that run; return how many were adopted."""
    run, count = current_run(), 0
    for ledger in sorted(Path(folder).rglob(LEDGER)):
        here = ledger.parent
        with _locked(here):
            entries = _ledger(here)
            for name, entry in entries.items():
                if entry.get("run") != run and _entry(here / name) is not None:
                    entry["run"] = run
                    count += 1
            _write_ledger(here, entries)
    return count


def _describe(path: Path) -> str:
    st = path.lstat()
    if stat.S_ISLNK(st.st_mode):
        return "a symbolic link"
    if stat.S_ISDIR(st.st_mode):
        return "a folder"
    if stat.S_ISREG(st.st_mode):
        return "a file"
    return "a device, FIFO or socket"


def _check_parent(path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder we may write in."""
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        if parent.is_symlink():
            break
        parent = parent.parent
    if not parent.is_dir():
        raise OutputRefused(f"{path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputRefused(f"{path}: no permission to write in {parent}")


RESUME_HINT = "choose another --out, or --resume to finish that run"  # (cocarry run's)


def claim_file(path: Path, hint: str = "write it elsewhere") -> Path:
    """Check that cocarry may write the file ``path``: it is new, or cocarry's own.
    ``hint``: what to do about an earlier run's result there (the command's options)."""
    path = Path(path)
    _check_parent(path)
    if (path.is_symlink() or path.exists()) and not is_own(path):
        if _entry(path) is not None:
            raise OutputRefused(
                f"{path}: an earlier run's result; cocarry never replaces one ({hint})"
            )
        raise OutputRefused(
            f"{path}: {_describe(path)} already there that cocarry did not write; "
            "refusing to replace it (move it away or choose another path)"
        )
    return path


def claim_folder(path: Path, names: Iterable[str] = (), hint: str = "write it elsewhere") -> Path:
    """Check that cocarry may write ``names`` into the folder ``path``.

    The folder may exist with other things in it (they are left alone); it must be a
    folder, and each of ``names`` that is already there must be cocarry's own
    (:func:`claim_file`, with ``hint``).
    """
    path = Path(path)
    _check_parent(path)
    if path.is_symlink() and not path.is_dir():
        raise OutputRefused(f"{path}: a symbolic link, not a folder")
    if path.exists() and not path.is_dir():
        raise OutputRefused(f"{path}: {_describe(path)}, not a folder")
    if path.is_dir():
        for name in names:
            claim_file(path / name, hint)
    return path


def claim_new_folder(path: Path) -> Path:
    """Check that the folder ``path`` (replaced as a whole) is new or cocarry's own: as
    :func:`claim_file` checks a file (:func:`is_own` knows a folder cocarry wrote)."""
    return claim_file(path)


def fresh(base: Path) -> Path:
    """A default output folder: ``base`` if it is free (missing or empty), else the first
    free of ``base-2``, ``base-3``, … (an earlier run's results are never written over)."""
    base = Path(base)
    for n in range(1, 10_000):
        path = base if n == 1 else base.with_name(f"{base.name}-{n}")
        if not os.path.lexists(path) or (path.is_dir() and not any(path.iterdir())):
            return path
    raise OutputRefused(f"{base}: 9999 earlier outputs beside it; choose a folder with --out")


def latest(base: Path) -> Path:
    """The last of ``base``, ``base-2``, … that exists (what ``--resume`` continues)."""
    base, found = Path(base), Path(base)
    for n in range(2, 10_000):
        path = base.with_name(f"{base.name}-{n}")
        if not path.exists():
            return found
        found = path
    return found


def commit(tmp: Path, path: Path) -> None:
    """Move the finished temporary file ``tmp`` onto ``path`` (checked again first)."""
    claim_file(path)
    os.chmod(tmp, _umask_mode())
    os.replace(tmp, path)
    _remember(path)


def commit_folder(tmp: Path, path: Path) -> None:
    """Move the finished temporary folder ``tmp`` onto ``path``, removing only an
    earlier output of cocarry's there."""
    claim_new_folder(path)
    if path.exists():
        shutil.rmtree(path)
    os.replace(tmp, path)
    _remember(path)


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file, so a crash leaves the old file."""
    path = Path(path)
    claim_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        commit(Path(tmp), path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def staged(path: Path, suffix: str = ""):
    """A temporary path beside ``path`` to draw into; committed onto ``path`` on success."""
    path = Path(path)
    claim_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        commit(Path(tmp), path)
    finally:
        Path(tmp).unlink(missing_ok=True)


Content = bytes | Callable[[Path], None]


def write_group(folder: Path, contents: Mapping[str, Content], last: str, stale=()) -> list[Path]:
    """Write a group of files into ``folder`` so that it is all old or all new.

    Every file (bytes, or a function that writes the given path) is first written in full
    under a temporary name: a full disk or a failed drawing stops here, with the old files
    untouched. Then ``last`` (the file that says the group is complete) is removed, the
    others are moved into place, ``stale`` (earlier outputs of the group not written this
    time) are removed, and ``last`` is moved into place. A folder holding ``last`` holds
    one whole group.
    """
    names = [*contents]
    claim_folder(folder, [*names, *stale])
    folder.mkdir(parents=True, exist_ok=True)
    tmps: dict[str, Path] = {}
    try:
        for name, content in contents.items():
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=Path(name).suffix)
            tmps[name] = Path(tmp)
            if isinstance(content, bytes):
                with os.fdopen(fd, "wb") as f:
                    f.write(content)
                    f.flush()
                    os.fsync(f.fileno())
            else:
                os.close(fd)
                content(Path(tmp))
        claim_folder(folder, [*names, *stale])
        (folder / last).unlink(missing_ok=True)
        for name in [n for n in names if n != last]:
            commit(tmps[name], folder / name)
        for name in stale:
            if (folder / name).exists():
                (folder / name).unlink()
        commit(tmps[last], folder / last)
    finally:
        for tmp in tmps.values():
            tmp.unlink(missing_ok=True)
    return [folder / n for n in names]
