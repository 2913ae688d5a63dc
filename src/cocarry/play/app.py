"""``cocarry play``: the window, the input and the loop around the unchanged episode.

Nothing here changes the simulation: the world, the sensor, the faults and the
``PIACycle`` are those of ``cocarry simulate`` (:class:`cocarry.experiments.episode.loop.Episode`);
only the person is the player (:class:`cocarry.play.person.PlayedPerson`). pygame-ce is
imported when a game starts, so the rest of cocarry never needs it.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cocarry import jit
from cocarry.experiments.episode.loop import Episode
from cocarry.experiments.episode.result import EpisodeResult
from cocarry.files import staged, write_atomic
from cocarry.humans.profiles import HumanProfile
from cocarry.play.display import (
    UNSEEN_DRIVERS,
    PlayError,
    no_display_message,
    pygame_ce,
    unseen_driver,
)
from cocarry.play.person import PlayedPerson, PlayInput
from cocarry.play.script import ScriptEvent
from cocarry.play.view import View
from cocarry.scenarios.loader import LoadedScenario

_WALK_KEYS = {"w": (0, 1), "up": (0, 1), "s": (0, -1), "down": (0, -1),
              "a": (-1, 0), "left": (-1, 0), "d": (1, 0), "right": (1, 0)}  # fmt: skip


class NotedSignals:
    """Ctrl-C and SIGTERM, noted instead of raised while the block runs (the first one
    noted is :attr:`received`, by name).

    A person's playing is never cut in the middle of a tick: the game's loop sees the
    signal at its next frame and ends the episode there, marked ``interrupted``; and the
    writing of a played run is never cut short (:meth:`raise_received` after it acts on
    the signal as it would have). Outside the main thread (where no handler can be set)
    signals act as before.
    """

    def __init__(self) -> None:
        self.received: str | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> NotedSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._previous[signum] = signal.signal(signum, self._note)
        return self

    def _note(self, signum: int, frame: Any) -> None:
        if self.received is None:
            self.received = signal.Signals(signum).name

    def __exit__(self, *exc: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def raise_received(self) -> None:
        """Once the block is done: the noted signal, as if it came now."""
        if self.received is not None:
            signal.raise_signal(signal.Signals[self.received])


class _BufferedRecorder:
    """Holds one attempt's ticks so that a restart leaves the bag with the final attempt."""

    def __init__(self) -> None:
        self.loaded: Any = None
        self.ticks: list[tuple[Any, Any, Any, Any]] = []

    def start(self, loaded: Any) -> None:
        self.loaded = loaded
        self.ticks = []

    def tick(self, perception, command, info, geometry) -> None:
        self.ticks.append((perception, command, info, geometry))

    def flush(self, recorder: Any) -> None:
        recorder.start(self.loaded)
        for tick in self.ticks:
            recorder.tick(*tick)


@dataclass
class PlayOutcome:
    """What a game produced: the episode's result and the last frame's drawn elements."""

    result: EpisodeResult
    elements: list[dict[str, Any]] = field(default_factory=list)
    restarts: int = 0
    #: why the game ended before the episode did, if not by the player's own quit:
    #: ``"SIGINT"``, ``"SIGTERM"`` or ``"window lost: …"`` (the episode is ``interrupted``)
    interrupted: str | None = None


class Game:
    """One game: an episode, the player's input, the window."""

    def __init__(
        self,
        loaded: LoadedScenario,
        profile: HumanProfile,
        seed: int,
        script: list[ScriptEvent] | None = None,
        size: tuple[int, int] = (1280, 800),
        realtime: bool | None = None,
        buffered: bool = False,
    ) -> None:
        self.pg = pygame_ce()
        self.loaded = loaded
        self.profile = profile
        self.seed = seed
        self.script = list(script) if script is not None else None
        self.realtime = (script is None) if realtime is None else realtime
        self.size = size
        self.inputs = PlayInput()
        self.held: set[str] = set()
        self.paused = False
        self.help = False
        self.quit = False
        self.restarts = 0
        self.clock_s = 0.0  # the play clock: what script times refer to
        self.buffer = _BufferedRecorder() if buffered else None
        self._new_episode()

    def _new_episode(self) -> None:
        s = self.loaded.scenario
        params = self.loaded.cycle_params
        self.inputs.mouse = None
        self.inputs.pull = None
        self.person = PlayedPerson(
            self.inputs,
            self.loaded.grid,
            params.geometry.human_radius_m,
            self.loaded.sim_params.dt,
            s.buttons_enabled,
            params.intention.buttons,
            walk_speed_mps=self.profile.walk_speed_mps,
            walk_accel_mps2=self.profile.walk_accel_mps2,
        )
        self.episode = Episode(
            self.loaded,
            self.profile,
            self.seed,
            recorder=self.buffer,
            person=self.person,
            human_name="player",
        )

    # --- input ------------------------------------------------------------------------

    def key_down(self, key: str) -> None:
        if key == "escape":
            self.quit = True
        elif key == "space":
            self.paused = not self.paused
        elif key == "r":
            self.restarts += 1
            self._new_episode()
        elif key == "h":
            self.help = not self.help
        self.held.add(key)
        self._update_held()

    def key_up(self, key: str) -> None:
        self.held.discard(key)
        self._update_held()

    def _update_held(self) -> None:
        wx = sum(_WALK_KEYS[k][0] for k in self.held if k in _WALK_KEYS)
        wy = sum(_WALK_KEYS[k][1] for k in self.held if k in _WALK_KEYS)
        norm = math.hypot(wx, wy)
        self.inputs.walk = (wx / norm, wy / norm) if norm else (0.0, 0.0)
        for i in range(5):
            self.inputs.buttons[i] = str(i + 1) in self.held

    def _apply_script(self) -> None:
        while self.script and self.script[0].t <= self.clock_s + 1e-9:
            e = self.script.pop(0)
            if e.kind == "pull":
                self.inputs.pull, self.inputs.mouse = e.point, None
            elif e.kind == "mouse":
                self.inputs.mouse, self.inputs.pull = e.point, None
            elif e.kind == "release":
                self.inputs.mouse = self.inputs.pull = None
            elif e.kind == "key_down":
                self.key_down(e.key)
            elif e.kind == "key_up":
                self.key_up(e.key)

    def _live_events(self, view: View) -> None:
        pg = self.pg
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self.quit = True
            elif event.type == pg.KEYDOWN:
                name = pg.key.name(event.key)
                self.key_down(name)
            elif event.type == pg.KEYUP:
                self.key_up(pg.key.name(event.key))
            elif event.type == pg.MOUSEBUTTONDOWN and event.button == 1:
                self.inputs.mouse, self.inputs.pull = view.to_map(event.pos), None
            elif event.type == pg.MOUSEMOTION and self.inputs.mouse is not None:
                self.inputs.mouse = view.to_map(event.pos)
            elif event.type == pg.MOUSEBUTTONUP and event.button == 1:
                self.inputs.mouse = None
            elif event.type == pg.VIDEORESIZE:
                view.resize(event.size)
        self._gamepad()

    def _gamepad(self) -> None:
        pg = self.pg
        if not pg.joystick.get_init() or pg.joystick.get_count() == 0:
            return
        pad = pg.joystick.Joystick(0)

        def axis(k: int) -> float:
            v = pad.get_axis(k) if k < pad.get_numaxes() else 0.0
            return 0.0 if abs(v) < 0.15 else v

        if not any(k in self.held for k in _WALK_KEYS):
            self.inputs.walk = (axis(0), -axis(1))
        rx, ry = axis(3), -axis(4)
        if rx or ry:
            self.inputs.pull = (0.3 * rx, 0.3 * ry)  # the right stick pulls, up to 0.3 m
        elif self.inputs.pull is not None and self.script is None:
            self.inputs.pull = None
        for i in range(min(5, pad.get_numbuttons())):
            if pad.get_button(i):
                self.inputs.buttons[i] = True

    # --- the loop ---------------------------------------------------------------------

    def run(
        self,
        screenshot: Path | None = None,
        on_tick: Callable[[float, float], None] | None = None,
    ) -> PlayOutcome:
        pg = self.pg
        try:
            pg.display.init()
            pg.font.init()
            driver = pg.display.get_driver()
            if self.script is None and driver in UNSEEN_DRIVERS:
                raise PlayError(no_display_message(unseen_driver(driver)))
            screen = pg.display.set_mode(self.size, pg.RESIZABLE)
        except pg.error as err:
            pg.display.quit()
            raise PlayError(no_display_message(str(err))) from None
        except PlayError:
            pg.display.quit()
            raise
        pg.display.set_caption(f"cocarry play · {self.loaded.scenario.name}")
        pg.joystick.init()
        view = View(pg, self.loaded, screen.get_size())
        interrupted: str | None = None
        try:
            with NotedSignals() as stop:
                try:
                    self._loop(screen, view, on_tick, stop)
                except pg.error as err:  # the display went away under the game
                    interrupted = f"window lost: {err}"
                interrupted = interrupted or stop.received
            if interrupted is None:
                self._last_frame(screen, view, screenshot)
        finally:
            pg.display.quit()
        ended_by = "quit" if interrupted is None else "interrupted"
        result = self.episode.finish(None if self.episode.done else ended_by)
        return PlayOutcome(result, list(view.elements), self.restarts, interrupted)

    def _loop(self, screen: Any, view: View, on_tick, stop: NotedSignals) -> None:
        """Frames until the player quits, the script's episode ends or a signal comes."""
        pg = self.pg
        dt = self.loaded.sim_params.dt
        jit.settle()  # no full collection of the set-up's objects inside the loop (jit.settle)
        wall0 = time.perf_counter()
        frames = 0
        while not self.quit and stop.received is None:
            if self.script is None:
                self._live_events(view)
            else:
                pg.event.pump()
                self._apply_script()
            if self.quit:
                break
            if self.realtime:
                due = max(1, min(10, round((time.perf_counter() - wall0) / dt - self.clock_s / dt)))
            else:
                due = 1
            for _ in range(due):
                self.clock_s += dt
                if not self.paused and not self.episode.done:
                    self.episode.step()
                    if on_tick is not None:
                        on_tick(self.episode.state.t, self.loaded.scenario.time_limit_s)
            if self.episode.done and self.script is not None:
                break
            frames += 1
            if self.realtime or frames % 25 == 0:
                view.draw(screen, self)
                pg.display.flip()
            if self.realtime:
                time.sleep(max(0.0, wall0 + self.clock_s - time.perf_counter()))
            if self.script is not None and not self.script and self.episode.done:
                break

    def _last_frame(self, screen: Any, view: View, screenshot: Path | None) -> None:
        pg = self.pg
        view.draw(screen, self)
        pg.display.flip()
        if screenshot is not None:
            with staged(screenshot, suffix=screenshot.suffix or ".png") as tmp:
                pg.image.save(screen, str(tmp))
            write_atomic(
                screenshot.with_suffix(".elements.json"),
                json.dumps(view.elements, indent=1).encode("utf-8"),
            )


def run_play(
    loaded: LoadedScenario,
    profile: HumanProfile,
    seed: int = 0,
    script: list[ScriptEvent] | None = None,
    screenshot: Path | None = None,
    size: tuple[int, int] = (1280, 800),
    realtime: bool | None = None,
    recorder: Any = None,
    on_tick: Callable[[float, float], None] | None = None,
) -> PlayOutcome:
    """Play ``loaded`` as the person (live input, or ``script``); the result of the last attempt.

    ``recorder`` (open, as for ``run_episode``) receives the final attempt's ticks.
    """
    game = Game(loaded, profile, seed, script, size, realtime, buffered=recorder is not None)
    outcome = game.run(screenshot, on_tick)
    if recorder is not None and game.buffer is not None:
        game.buffer.flush(recorder)
    return outcome
