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
import re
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


TEMPORARY = ".cocarry-tmp"  # in the name of every temporary file a writer makes
_TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}" + re.escape(TEMPORARY) + r"(\.[A-Za-z0-9]+)?$")


def temporary(folder: Path, name: str, suffix: str = "") -> tuple[int, str]:
    """A new temporary file in ``folder`` for the output ``name`` (open descriptor, path):
    hidden, and marked as cocarry's (:data:`TEMPORARY`), so that one a killed run left
    behind is known for what it is and tidied (:func:`tidy`). ``suffix`` ends the name
    (a drawing's format is read from it)."""
    name = name.lstrip(".")
    return tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=f"{TEMPORARY}{suffix}")


def tidy(folder: Path) -> list[Path]:
    """Remove the temporary files a killed run of cocarry left under ``folder`` (at any
    depth): regular files named as :func:`temporary` names them, in folders that hold
    cocarry's ledger. Call it only while holding the folder (:func:`hold`): then no
    other cocarry writes there. Return what was removed."""
    removed = []
    for ledger in sorted(Path(folder).rglob(LEDGER)):
        for path in ledger.parent.iterdir():
            if not _TEMPORARY.match(path.name) or path.is_symlink():
                continue
            if path.is_file():
                path.unlink()
            elif path.is_dir():  # a bag being built (cocarry.io.record)
                shutil.rmtree(path)
            else:
                continue
            removed.append(path)
    return removed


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
    fd, tmp = temporary(folder, LEDGER)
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
    fd, tmp = temporary(path.parent, path.name)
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
    fd, tmp = temporary(path.parent, path.name, suffix)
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
            fd, tmp = temporary(folder, name, Path(name).suffix)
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


# --- a folder in use ---------------------------------------------------------------------

LOCK = ".cocarry-lock.json"  # in a folder a running command writes into


class FolderInUse(OutputRefused):
    """Another running command is writing into the folder."""


def _started(pid: int) -> int | None:
    """When the process ``pid`` started (clock ticks since boot, from ``/proc``): with the
    pid, it names one process, even after the pid is reused; None where unknown."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return int(text.rsplit(")", 1)[1].split()[19])


def _alive(holder: dict) -> bool:
    """Whether the process a lock names still runs (on another host: assumed so)."""
    import socket

    if holder.get("host") != socket.gethostname():
        return True
    pid = holder.get("pid")
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # another user's process: it runs
    started = _started(pid)
    return started is None or holder.get("started") in (None, started)


def _read_lock(lock: Path) -> dict | None:
    """A lock's content if it is cocarry's, else None (a file cocarry did not write)."""
    try:
        data = json.loads(lock.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("written_by") == "cocarry" else None


@contextlib.contextmanager
def hold(folder: Path, command: str):
    """Mark ``folder`` as in use by this process's ``command`` while the block runs.

    Another command holding it is refused with :class:`FolderInUse` ("in use by process
    N (cocarry run) since …"). A lock whose process has ended (killed, or the machine
    restarted) is stale: it is cocarry's own marker, and is taken over. A file of that
    name cocarry did not write is refused, as any output is. The lock goes when the block
    ends, however it ends; within one process, holding again is a no-op.
    """
    folder = Path(folder)
    claim_folder(folder)
    made = not os.path.lexists(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lock, me = folder / LOCK, os.getpid()
    with _locked(folder):  # the look and the taking as one step
        holder = _read_lock(lock) if os.path.lexists(lock) else None
        again = holder is not None and holder.get("pid") == me
        if not again:
            _take(lock, holder, command)
            tidy(folder)  # what a killed run left half-written
    if again:
        yield
        return
    try:
        yield
    finally:
        with _locked(folder):
            held = _read_lock(lock)
            if held is not None and held.get("pid") == me:
                lock.unlink()
        if made and not any(folder.iterdir()):
            folder.rmdir()  # made for a command that wrote nothing (refused, say)


def _take(lock: Path, holder: dict | None, command: str) -> None:
    """Write this process's ``lock``, unless ``holder`` (what is there, if cocarry's)
    still runs, or something not cocarry's is there."""
    import socket

    host = socket.gethostname()
    if os.path.lexists(lock) and holder is None:
        raise OutputRefused(
            f"{lock}: a file cocarry did not write where it keeps its lock; "
            "refusing to replace it (move it away or choose another --out)"
        )
    if holder is not None and _alive(holder):
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(holder.get("since", 0)))
        where = "" if holder.get("host") == host else f" on {holder.get('host')}"
        raise FolderInUse(
            f"{lock.parent}: in use by process {holder.get('pid')}{where} "
            f"({holder.get('command', 'cocarry')}) since {since}; wait for it to finish, or "
            f"choose another --out (if that process is gone, remove {lock})"
        )
    me = os.getpid()
    mine = {
        "written_by": "cocarry",
        "pid": me,
        "started": _started(me),
        "host": host,
        "since": time.time(),
        "command": command,
    }
    fd, tmp = temporary(lock.parent, LOCK)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(mine, f)
    os.replace(tmp, lock)  # over a stale lock of cocarry's: its process has ended
