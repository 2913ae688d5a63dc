"""The game itself, headless (SDL's dummy video driver), driven by scripts."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
pygame = pytest.importorskip("pygame")

from cocarry.humans import get_profile  # noqa: E402
from cocarry.play import parse_script  # noqa: E402
from cocarry.play.app import run_play  # noqa: E402
from cocarry.play.view import COLOURS  # noqa: E402
from cocarry.scenarios import load_scenario  # noqa: E402

PRESS = "events:\n  - {t: 2.0, key: '3'}\n"


@pytest.fixture(scope="module")
def paper4():
    return load_scenario("paper4")


def test_pressing_route_not_allowed_makes_the_robot_replan_and_reach_the_goal(paper4):
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=parse_script(PRESS))
    m = outcome.result.metrics
    assert m["success"] and m["end_reason"] == "goal reached"
    texts = [(e["source"], e["text"]) for e in outcome.result.events]
    assert ("person", "pressed button 3 (route_not_allowed)") in texts
    accepted = [e for e in outcome.result.events if e["text"].startswith("accepted route_not")]
    assert accepted and accepted[0]["t"] == pytest.approx(2.0, abs=0.011)
    assert m["replans"] >= 1 and m["collisions"] == 0
    # the replanned route goes round the other side of the wall: above it, never below
    routes = outcome.result.routes
    assert [r["reason"] for r in routes][:2] == ["start", "replan"]
    assert max(y for _, y in routes[1]["points"]) > 3.0


def test_dragging_against_the_task_makes_the_human_adversarial():
    loaded = load_scenario("paper1")
    script = parse_script("events:\n  - {t: 1.0, pull: [-0.3, 0.0]}\n  - {t: 7.0, release: true}\n")
    outcome = run_play(loaded, get_profile("volunteer1"), 0, script=script)
    m = outcome.result.metrics
    assert m["roles"]["adversarial"] > 0.3
    assert m["peak_human_force_N"] <= get_profile("volunteer1").max_force_N + 1e-6  # the arm
    assert m["success"]  # once released, the robot leads to the goal


def test_the_final_frame_shows_map_pair_forces_intentions_and_roles(paper4, tmp_path):
    shot = tmp_path / "frame.png"
    script = parse_script(PRESS + "  - {t: 3.0, pull: [0.05, 0.05]}\n  - {t: 4.0, key: escape}\n")
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=script, screenshot=shot)
    assert outcome.result.end_reason == "quit"
    assert outcome.result.metrics["time_s"] == pytest.approx(4.0, abs=0.02)
    image = pygame.image.load(str(shot))
    assert image.get_size() == (1280, 800)
    log = json.loads(shot.with_suffix(".elements.json").read_text())
    assert log == outcome.elements
    names = {e["name"] for e in log}
    for needed in (
        "goal", "robot", "person", "route", "sign", "virtual_obstacle", "arrow_f_e",
        "arrow_f_h", "arrow_f_des", "role_human", "role_robot", "button_3", "scale_bar",
        "projection",
    ):  # fmt: skip
        assert needed in names, needed
    by_name = {e["name"]: e for e in log}
    for name in ("goal", "robot", "person", "virtual_obstacle", "role_human", "role_robot"):
        e = by_name[name]
        assert tuple(image.get_at((e["x"], e["y"])))[:3] == tuple(e["colour"]), name
    assert by_name["virtual_obstacle"]["colour"] == list(COLOURS["virtual_obstacle"])
    from cocarry.types import IntentionKind

    validity = paper4.cycle_params.intention.validity(IntentionKind.ROUTE_NOT_ALLOWED)
    t_end = outcome.result.trace[-1]["t"]
    pressed = next(e["t"] for e in outcome.result.events if e["text"].startswith("accepted"))
    left = by_name["virtual_obstacle"]["remaining_s"]
    assert left == pytest.approx(validity - (t_end - pressed), abs=1e-9)
    last = outcome.result.trace[-1]
    assert by_name["role_human"]["role"] == last["role_human"]
    # the scale bar: 1 m on screen is what the view's scale says
    assert by_name["scale_bar"]["px_per_m"] > 50


@pytest.mark.parametrize("size", [(640, 400), (1920, 1080)])
def test_the_view_fits_any_window_size(paper4, size):
    script = parse_script("events:\n  - {t: 0.0, key: h}\n  - {t: 1.0, key: escape}\n")
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=script, size=size)
    for e in outcome.elements:
        assert 0 <= e["x"] < size[0] and 0 <= e["y"] < size[1], e
    assert "help" in {e["name"] for e in outcome.elements}


def test_restart_starts_the_episode_over(paper4):
    script = parse_script("events:\n  - {t: 1.0, key: r}\n  - {t: 1.5, key: escape}\n")
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=script)
    assert outcome.restarts == 1
    assert outcome.result.metrics["time_s"] == pytest.approx(0.5, abs=0.02)


def test_pause_holds_the_simulation_while_the_play_clock_runs(paper4):
    script = parse_script(
        "events:\n  - {t: 1.0, key: space}\n  - {t: 3.0, key: space}\n  - {t: 4.0, key: escape}\n"
    )
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=script)
    assert outcome.result.metrics["time_s"] == pytest.approx(2.0, abs=0.02)


def _cli(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "cocarry", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "SDL_VIDEODRIVER": "dummy", **(env or {})},
    )


def test_cli_play_writes_what_simulate_writes_and_records(tmp_path):
    script = tmp_path / "s.yaml"
    script.write_text(PRESS)
    out = tmp_path / "out"
    bag = tmp_path / "play.mcap"
    r = _cli("play", "paper4", "--script", str(script), "--out", str(out), "--record", str(bag))
    assert r.returncode == 0, r.stderr
    assert "paper4 · player: success" in r.stdout
    for name in ("episode.json", "trace.csv", "trajectory.png", "run.json"):
        assert (out / name).exists(), name
    episode = json.loads((out / "episode.json").read_text())
    assert episode["human"] == "player" and episode["button_presses"] == 1
    from mcap.reader import make_reader

    with bag.open("rb") as f:
        summary = make_reader(f).get_summary()
    counts = {
        c.topic: summary.statistics.channel_message_counts[k] for k, c in summary.channels.items()
    }
    ticks = len((out / "trace.csv").read_text().splitlines()) - 1
    assert counts["/cmd_vel"] == ticks  # the final attempt, every tick


def test_cli_play_bad_script_is_exit_2_with_one_line(tmp_path):
    script = tmp_path / "s.yaml"
    script.write_text("events: [{t: 1, key: q}]\n")
    r = _cli("play", "paper4", "--script", str(script), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "unknown key 'q'" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_without_pygame_ce_play_says_how_to_install_it(tmp_path):
    code = (
        "import sys; sys.modules['pygame'] = None\n"
        "from cocarry.cli import main; sys.argv = ['cocarry', 'play', 'paper1']; main()"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 2
    assert "pip install 'cocarry[play]'" in r.stderr


def test_without_a_display_live_play_says_what_to_do(tmp_path):
    r = _cli("play", "paper1", "--out", str(tmp_path / "o"), env={"SDL_VIDEODRIVER": "nosuch"})
    assert r.returncode == 2
    assert "SDL_VIDEODRIVER=dummy" in r.stderr
    assert Path(tmp_path / "o").exists() is False


def test_play_without_a_display_says_so_instead_of_running_unseen(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from cocarry.cli import app

    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    result = CliRunner().invoke(app, ["play", "paper4", "--out", str(tmp_path / "ep")])
    assert result.exit_code == 2
    assert "needs a display" in result.stderr and "--script" in result.stderr
    assert not (tmp_path / "ep").exists()


def test_a_signal_during_a_game_ends_it_at_a_frame_and_keeps_the_episode_so_far(paper4):
    import signal

    def interrupt_at_2s(t, limit):
        if abs(t - 2.0) < 1e-9:
            signal.raise_signal(signal.SIGTERM)

    previous = signal.getsignal(signal.SIGTERM)
    script = parse_script("events:\n  - {t: 1.0, pull: [0.05, 0.0]}\n  - {t: 60.0, key: escape}\n")
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=script, on_tick=interrupt_at_2s)
    assert outcome.interrupted == "SIGTERM"
    assert outcome.result.end_reason == "interrupted"
    assert outcome.result.metrics["time_s"] == pytest.approx(2.0, abs=0.02)
    assert not outcome.result.metrics["success"]
    assert signal.getsignal(signal.SIGTERM) is previous  # the game's handler is gone again


def test_a_lost_window_ends_the_game_with_the_episode_so_far(paper4, monkeypatch):
    flips = []

    def flip():
        flips.append(1)
        if len(flips) > 3:
            raise pygame.error("video system not initialized")

    monkeypatch.setattr(pygame.display, "flip", flip)
    script = parse_script("events:\n  - {t: 60.0, key: escape}\n")
    outcome = run_play(paper4, get_profile("volunteer1"), 0, script=script)
    assert outcome.interrupted == "window lost: video system not initialized"
    assert outcome.result.end_reason == "interrupted"
    # 25 ticks a drawn frame without --realtime: the fourth drawing failed at 1.0 s
    assert outcome.result.metrics["time_s"] == pytest.approx(1.0, abs=0.02)


def test_live_play_on_a_driver_that_shows_nothing_is_refused(paper4):
    from cocarry.play.display import PlayError

    def unseen(t, limit):
        raise AssertionError(f"a live game ran unseen to {t} s")

    with pytest.raises(PlayError, match="SDL_VIDEODRIVER=dummy shows no window"):
        run_play(paper4, get_profile("volunteer1"), 0, script=None, on_tick=unseen)


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_cli_play_interrupted_writes_the_episode_so_far_and_says_where(tmp_path, signame):
    import signal
    import time

    script = tmp_path / "s.yaml"
    script.write_text("events:\n  - {t: 0.5, pull: [0.05, 0.0]}\n  - {t: 50.0, key: escape}\n")
    out, bag = tmp_path / "out", tmp_path / "play.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cocarry", "play", "paper4", "--script", str(script), "--realtime",
         "--out", str(out), "--record", str(bag)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "SDL_VIDEODRIVER": "dummy"},
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".play.mcap.*")) and time.monotonic() < deadline:
        time.sleep(0.05)  # the bag's temporary folder: the game is about to start
    time.sleep(2.0)  # a couple of seconds of playing, paced to the wall clock
    proc.send_signal(getattr(signal, signame))
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert f"play interrupted ({signame})" in stderr and str(out) in stderr
    episode = json.loads((out / "episode.json").read_text())
    assert episode["end_reason"] == "interrupted" and episode["time_s"] > 0.5
    ticks = len((out / "trace.csv").read_text().splitlines()) - 1
    assert ticks == round(episode["time_s"] / 0.01) + 1 or ticks == round(episode["time_s"] / 0.01)
    assert bag.exists()  # the played ticks are in the bag too


def test_cli_live_play_on_the_dummy_driver_explains_itself_instead_of_running_unseen(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "cocarry", "play", "paper4", "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=60,
        env={**os.environ, "SDL_VIDEODRIVER": "dummy"},
    )  # fmt: skip
    assert r.returncode == 2
    assert "SDL_VIDEODRIVER=dummy shows no window" in r.stderr and "--script FILE" in r.stderr
    assert not (tmp_path / "o").exists()
