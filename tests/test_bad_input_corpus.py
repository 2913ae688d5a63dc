"""The bad-input corpus: every malformed file and argument exits 2 with a message that
names what is wrong, and never prints a traceback."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from cocarry.cli import app

ROOT = Path(__file__).parent / "corpus"
CORPUS = ROOT / "scenarios"


def cases(folder: str) -> list[Path]:
    """The corpus files of ``folder`` (each opens with ``# expect: NEEDLE``)."""
    return sorted(
        p for p in (ROOT / folder).glob("*.yaml") if p.read_bytes().startswith(b"# expect: ")
    )


SCENARIOS = cases("scenarios")
TOPICS = cases("topics")
LIVE = cases("live")
HANG_S = 60  # a refusal takes well under a second: a case running this long hangs


def expectation(path: Path) -> str:
    first = path.read_bytes().splitlines()[0].decode()
    return first.removeprefix("# expect: ")


@pytest.fixture
def no_hang():
    """Fail a case that runs for a minute (a hang: a FIFO read, an expanding alias)
    instead of letting it stall the suite."""
    import signal

    def hung(signum, frame):
        raise AssertionError(f"still running after {HANG_S} s: a hang, not a refusal")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(HANG_S)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def assert_clean_refusal(result, *needles: str, path: Path | None = None) -> None:
    """Exit 2 and one line holding every needle; with ``path``, the line names it and the
    needles are looked for in the rest (a case's file name does not count)."""
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    line = lines[0]
    if path is not None:
        assert str(path) in line, (str(path), line)
        line = line.replace(str(path), "")
    for needle in needles:
        assert needle in line, (needle, lines[0])
    assert "Traceback" not in result.output + result.stderr


def test_the_corpus_is_large_enough():
    # 43 scenario cases from the first hardening round; the second added the rest
    assert len(SCENARIOS) >= 40 + 60
    assert len(TOPICS) >= 8 and len(LIVE) >= 8


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_a_bad_scenario_file_is_refused_by_name(path, tmp_path, no_hang):
    before = snapshot(ROOT)
    result = CliRunner().invoke(app, ["simulate", str(path), "--out", str(tmp_path / "out")])
    assert_clean_refusal(result, expectation(path), path=path)
    assert not (tmp_path / "out").exists()
    assert snapshot(ROOT) == before  # nothing written beside the input, nothing changed


@pytest.mark.parametrize("path", TOPICS, ids=[p.stem for p in TOPICS])
def test_a_bad_topic_mapping_is_refused_by_name(path, tmp_path, no_hang):
    bag = tmp_path / "any.mcap"  # the mapping is read before the bag
    bag.write_bytes(b"not a bag at all" * 64)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["replay", str(bag), "--topics", str(path), "--out", str(out)])
    assert_clean_refusal(result, expectation(path), path=path)
    assert not out.exists()


@pytest.mark.parametrize("path", LIVE, ids=[p.stem for p in LIVE])
def test_a_bad_live_configuration_is_refused_by_name(path, tmp_path, no_hang):
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app, ["live", "--config", str(path), "--dry-run", "--out", str(out)]
    )
    assert_clean_refusal(result, expectation(path), path=path)
    assert not out.exists()


def test_a_huge_file_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "huge.yaml"
    with path.open("w") as f:
        f.write("name: huge\n")
        f.write("# padding\n" * 300_000)
    result = CliRunner().invoke(app, ["simulate", str(path)])
    assert_clean_refusal(result, str(path), "too large for a scenario file")


def test_a_binary_file_is_refused(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    result = CliRunner().invoke(app, ["simulate", str(path)])
    assert_clean_refusal(result, str(path))


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["simulate", "paper9"], "no such scenario file"),
        (["simulate", "paper1", "--human", "nobody"], "unknown human profile 'nobody'"),
        (["scenarios", "--show", "paper0"], "unknown scenario 'paper0'"),
        (["run", "--seeds", "-1"], "--seeds must be at least 1"),
        (["run", "--jobs", "-2"], "--jobs must be 0 (one per core) or more, got -2"),
        (["simulate", "paper1", "--seed", "-1"], "--seed must be 0 or more, got -1"),
        (["sweep", "paper2", "--set", "force.f_max_N"], "expected PATH=V1,V2"),
        (["sweep", "paper2", "--set", "force.f_max_N=1,.nan"], "values must be finite"),
        (["sweep", "paper2", "--set", "a.b.c=1"], "GROUP.NAME"),
        (["sweep", "paper2", "--set", "planner.resolution_m=0"], "resolution_m"),
        (["replay", "nothing.mcap"], "no such bag"),
    ],
)
def test_bad_arguments_are_refused(args, needle, tmp_path):
    result = CliRunner().invoke(
        app,
        [*args, "--out", str(tmp_path / "out")] if args[0] in ("run", "sweep", "replay") else args,
    )
    assert_clean_refusal(result, needle)


def test_a_corrupt_bag_and_a_bad_topic_map_are_refused(tmp_path):
    bag = tmp_path / "noise.mcap"
    bag.write_bytes(b"not a bag at all" * 64)
    assert_clean_refusal(CliRunner().invoke(app, ["replay", str(bag)]), str(bag), "not a readable")
    folder = tmp_path / "folder_bag"
    folder.mkdir()
    assert_clean_refusal(CliRunner().invoke(app, ["replay", str(folder)]), str(folder))
    topics = tmp_path / "topics.yaml"
    topics.write_text("- not\n- a mapping\n")
    result = CliRunner().invoke(app, ["replay", str(bag), "--topics", str(topics)])
    assert_clean_refusal(result, str(topics), "must be a mapping")
