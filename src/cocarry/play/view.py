"""``cocarry play``'s drawing: the map, the pair, the forces, the plans and the panel.

:class:`View` draws a :class:`~cocarry.play.app.Game` onto a pygame surface and logs what
it drew where (``elements``, for tests and screenshots); it never changes the game.
"""

from __future__ import annotations

import math
from typing import Any

from cocarry.scenarios.loader import LoadedScenario

COLOURS = {
    "background": (250, 250, 247),
    "floor": (255, 255, 255),
    "wall": (30, 30, 30),
    "obstacle": (120, 120, 120),
    "forbidden": (250, 205, 205),
    "sign": (200, 30, 30),
    "passage": (120, 170, 230),
    "goal": (0, 160, 80),
    "route": (60, 110, 220),
    "waypoint": (60, 110, 220),
    "robot": (40, 40, 110),
    "bar": (150, 90, 30),
    "person": (230, 140, 20),
    "hand": (230, 140, 20),
    "f_e": (20, 150, 60),
    "f_h": (235, 100, 0),
    "f_des": (140, 40, 170),
    "virtual_obstacle": (220, 60, 60),
    "subgoal": (0, 150, 170),
    "text": (20, 20, 20),
    "muted": (110, 110, 110),
    "panel": (238, 238, 232),
    "stop": (200, 0, 0),
    "button_on": (255, 200, 0),
    "button_off": (205, 205, 205),
}
PROJECTION_COLOURS = [(90, 90, 200), (200, 90, 90), (60, 160, 160), (160, 120, 40)]


class View:
    """Draws the map and the cycle's state, scaled to the window; logs what it drew."""

    def __init__(self, pg, loaded: LoadedScenario, size: tuple[int, int]) -> None:
        from cocarry.experiments.reports.picture import ROLE_COLOURS

        self.pg = pg
        self.loaded = loaded
        self.role_colours = {
            k: tuple(int(v[i : i + 2], 16) for i in (1, 3, 5)) for k, v in ROLE_COLOURS.items()
        }
        self.elements: list[dict[str, Any]] = []
        self.resize(size)

    def resize(self, size: tuple[int, int]) -> None:
        w, h = max(320, size[0]), max(240, size[1])
        self.size = (w, h)
        self.panel_w = max(220, int(w * 0.26))
        x0, y0, x1, y1 = self.loaded.scenario.bounds()
        margin = max(12, int(min(w, h) * 0.03))
        map_w, map_h = w - self.panel_w - 2 * margin, h - 2 * margin - 30
        self.scale = max(1e-3, min(map_w / (x1 - x0), map_h / (y1 - y0)))  # px per m
        self.ox = margin + (map_w - (x1 - x0) * self.scale) / 2
        self.oy = margin + (map_h - (y1 - y0) * self.scale) / 2
        self.bounds = (x0, y0, x1, y1)
        self.line_h = max(14, int(h / 42))
        pg = self.pg
        self.font = pg.font.Font(None, self.line_h + 4)
        self.small = pg.font.Font(None, self.line_h)
        self.big = pg.font.Font(None, int(self.line_h * 1.6))

    def to_screen(self, x: float, y: float) -> tuple[int, int]:
        x0, _, _, y1 = self.bounds
        return round(self.ox + (x - x0) * self.scale), round(self.oy + (y1 - y) * self.scale)

    def to_map(self, pos: tuple[int, int]) -> tuple[float, float]:
        x0, _, _, y1 = self.bounds
        return x0 + (pos[0] - self.ox) / self.scale, y1 - (pos[1] - self.oy) / self.scale

    def _log(self, name: str, pos: tuple[int, int], colour: tuple[int, int, int], **extra) -> None:
        self.elements.append(
            {"name": name, "x": int(pos[0]), "y": int(pos[1]), "colour": list(colour), **extra}
        )

    def _text(self, screen, text: str, pos, colour=None, font=None) -> Any:
        surf = (font or self.font).render(text, True, colour or COLOURS["text"])
        return screen.blit(surf, pos)

    def _arrow(self, screen, name: str, start, vec, colour) -> None:
        """An arrow of ``vec`` (normalised force × 1 m) from ``start`` (map)."""
        pg = self.pg
        x, y = start
        length = math.hypot(*vec)
        if length < 0.02:
            return
        a = self.to_screen(x, y)
        b = self.to_screen(x + vec[0], y + vec[1])
        width = max(3, int(self.scale * 0.03))
        pg.draw.line(screen, colour, a, b, width)
        ux, uy = (b[0] - a[0]) / max(1, math.dist(a, b)), (b[1] - a[1]) / max(1, math.dist(a, b))
        head = max(8, width * 3)
        left = (b[0] - head * ux + head * 0.5 * uy, b[1] - head * uy - head * 0.5 * ux)
        right = (b[0] - head * ux - head * 0.5 * uy, b[1] - head * uy + head * 0.5 * ux)
        pg.draw.polygon(screen, colour, [b, left, right])
        mid = ((a[0] + b[0]) // 2, (a[1] + b[1]) // 2)
        self._log(name, mid, colour, length_m=round(length, 3))

    def draw(self, screen, game: Any) -> None:
        if screen.get_size() != self.size:
            self.resize(screen.get_size())
        self.elements = []
        screen.fill(COLOURS["background"])
        self._draw_map(screen)
        ep = game.episode
        info, state = ep.info, ep.state
        if info is not None:
            self._draw_plans(screen, info, info.t)
        self._draw_goal(screen)
        self._draw_pair(screen, state, game)
        if info is not None:
            f_max = self.loaded.cycle_params.force.f_max_N
            c = info.c_origin
            th = state.robot.theta
            cos, sin = math.cos(th), math.sin(th)

            def to_map(f):  # frame C (robot heading) to map, normalised to f_max = 1 m
                return ((f[0] * cos - f[1] * sin) / f_max, (f[0] * sin + f[1] * cos) / f_max)

            self._arrow(screen, "arrow_f_e", c, to_map(info.f_env), COLOURS["f_e"])
            self._arrow(screen, "arrow_f_h", c, to_map(info.f_h), COLOURS["f_h"])
            self._arrow(screen, "arrow_f_des", c, to_map(info.f_des), COLOURS["f_des"])
        self._scale_bar(screen)
        self._panel(screen, game)
        if game.help:
            self._help(screen)
        if ep.done:
            self._banner(screen, ep.reason)
        elif game.paused:
            self._banner(screen, "paused (Space to go on)")

    def _draw_map(self, screen) -> None:
        pg = self.pg
        loaded = self.loaded
        x0, y0, x1, y1 = self.bounds
        tl, br = self.to_screen(x0, y1), self.to_screen(x1, y0)
        pg.draw.rect(screen, COLOURS["floor"], pg.Rect(tl, (br[0] - tl[0], br[1] - tl[1])))
        for sign in loaded.signs:
            pts = [self.to_screen(x, y) for x, y in sign.forbidden.exterior.coords]
            pg.draw.polygon(screen, COLOURS["forbidden"], pts)
        for passage in loaded.passages:
            pts = [self.to_screen(x, y) for x, y in passage.region.exterior.coords]
            pg.draw.polygon(screen, COLOURS["passage"], pts, 2)
        for poly in loaded.obstacles.polygons:
            pts = [self.to_screen(x, y) for x, y in poly.exterior.coords]
            pg.draw.polygon(screen, COLOURS["obstacle"], pts)
        pg.draw.rect(screen, COLOURS["wall"], pg.Rect(tl, (br[0] - tl[0], br[1] - tl[1])), 3)
        for sign in loaded.signs:
            p = self.to_screen(*sign.position)
            r = max(6, int(self.scale * 0.12))
            pg.draw.circle(screen, COLOURS["sign"], p, r)
            pg.draw.line(screen, (255, 255, 255), (p[0] - r // 2, p[1]), (p[0] + r // 2, p[1]), 3)
            self._log("sign", p, COLOURS["sign"])

    def _draw_goal(self, screen) -> None:
        gx, gy = self.loaded.scenario.goal
        g = self.to_screen(gx, gy)
        r = max(6, int(self.scale * 0.15))
        self.pg.draw.circle(screen, COLOURS["goal"], g, r)
        self._text(screen, "goal", (g[0] + r + 2, g[1] - r), COLOURS["goal"], self.small)
        self._log("goal", g, COLOURS["goal"])

    def _draw_plans(self, screen, info, t: float) -> None:
        pg = self.pg
        for k, proj in enumerate(info.projections):
            if len(proj.path) < 2:
                continue
            colour = PROJECTION_COLOURS[k % len(PROJECTION_COLOURS)]
            pts = [self.to_screen(x, y) for x, y, _ in proj.path]
            for a, b in zip(pts[:-1:2], pts[1::2], strict=False):  # dashed
                pg.draw.line(screen, colour, a, b, 2)
            self._text(screen, proj.option, (pts[-1][0] + 4, pts[-1][1] - 6), colour, self.small)
            self._log("projection", pts[-1], colour, option=proj.option)
        if info.route is not None and len(info.route.points) >= 2:
            pts = [self.to_screen(float(x), float(y)) for x, y in info.route.points]
            pg.draw.lines(screen, COLOURS["route"], False, pts, 2)
            self._log("route", pts[len(pts) // 2], COLOURS["route"])
        w = self.to_screen(*info.waypoint)
        pg.draw.circle(screen, COLOURS["waypoint"], w, 4, 1)
        for intention in info.intentions:
            left = intention.remaining_s(t)
            shown = left if math.isfinite(left) else None  # None: until its sub-goal
            lasts = f"{left:.0f} s" if shown is not None else "until reached"
            if intention.disc is not None:
                x, y, r = intention.disc
                p = self.to_screen(x, y)
                pg.draw.circle(screen, COLOURS["virtual_obstacle"], p, max(3, int(r * self.scale)))
                self._text(
                    screen,
                    f"not allowed {lasts}",
                    (p[0] + 6, p[1] - 8),
                    COLOURS["stop"],
                    self.small,
                )
                self._log("virtual_obstacle", p, COLOURS["virtual_obstacle"], remaining_s=shown)
            if intention.subgoal is not None:
                p = self.to_screen(*intention.subgoal)
                r = max(6, int(self.scale * 0.1))
                pg.draw.polygon(
                    screen,
                    COLOURS["subgoal"],
                    [(p[0], p[1] - r), (p[0] + r, p[1]), (p[0], p[1] + r), (p[0] - r, p[1])],
                )
                self._text(
                    screen,
                    f"sub-goal {lasts}",
                    (p[0] + r + 2, p[1] - 6),
                    COLOURS["subgoal"],
                    self.small,
                )
                self._log("subgoal", p, COLOURS["subgoal"], remaining_s=shown)

    def _draw_pair(self, screen, s, game: Any) -> None:
        pg = self.pg
        g = self.loaded.cycle_params.geometry
        a, b = self.to_screen(*s.grasp), self.to_screen(*s.handle)
        pg.draw.line(screen, COLOURS["bar"], a, b, max(3, int(self.scale * 0.04)))
        r = self.to_screen(s.robot.x, s.robot.y)
        rr = max(5, int(g.robot_radius_m * self.scale))
        pg.draw.circle(screen, COLOURS["robot"], r, rr)
        head = self.to_screen(
            s.robot.x + g.robot_radius_m * math.cos(s.robot.theta),
            s.robot.y + g.robot_radius_m * math.sin(s.robot.theta),
        )
        pg.draw.line(screen, (255, 255, 255), r, head, 3)
        self._log(
            "robot",
            self.to_screen(
                s.robot.x - 0.5 * g.robot_radius_m * math.cos(s.robot.theta),
                s.robot.y - 0.5 * g.robot_radius_m * math.sin(s.robot.theta),
            ),
            COLOURS["robot"],
        )
        h = self.to_screen(s.human.x, s.human.y)
        pg.draw.circle(screen, COLOURS["person"], h, max(4, int(g.human_radius_m * self.scale)))
        self._log("person", h, COLOURS["person"])
        hand = game.person.hand
        if hand is not None and (game.inputs.mouse is not None or game.inputs.pull is not None):
            p = self.to_screen(*hand)
            pg.draw.circle(screen, COLOURS["hand"], p, 5, 2)
            pg.draw.line(screen, COLOURS["hand"], b, p, 1)

    def _scale_bar(self, screen) -> None:
        pg = self.pg
        x0, y0, _, _ = self.bounds
        left = self.to_screen(x0, y0)
        y = left[1] + 18
        length = int(self.scale)  # 1 m
        pg.draw.line(screen, COLOURS["text"], (left[0], y), (left[0] + length, y), 3)
        for x in (left[0], left[0] + length):
            pg.draw.line(screen, COLOURS["text"], (x, y - 5), (x, y + 5), 2)
        self._text(screen, "1 m", (left[0] + length + 6, y - 7), font=self.small)
        self._log("scale_bar", (left[0] + length // 2, y), COLOURS["text"], px_per_m=self.scale)

    def _panel(self, screen, game: Any) -> None:
        pg = self.pg
        w, h = self.size
        x = w - self.panel_w
        pg.draw.rect(screen, COLOURS["panel"], pg.Rect(x, 0, self.panel_w, h))
        ep = game.episode
        info = ep.info
        s = self.loaded.scenario
        lh = self.line_h + 6
        x += 12
        y = 10
        self._text(screen, f"{s.name} · player", (x, y), font=self.big)
        y += int(lh * 1.5)
        self._text(screen, f"t = {ep.state.t:5.1f} s of {s.time_limit_s:.0f} s", (x, y))
        y += lh
        if info is None:
            return
        for who, role in (("human", info.roles.human), ("robot", info.roles.robot)):
            colour = self.role_colours.get(role.value, (128, 128, 128))
            box = pg.Rect(x, y, self.panel_w - 24, lh - 2)
            pg.draw.rect(screen, colour, box)
            self._text(screen, f"{who}: {role.value}", (x + 6, y + 3), (255, 255, 255))
            self._log(f"role_{who}", (box.right - 6, box.centery), colour, role=role.value)
            y += lh
        self._text(screen, f"i_im = {info.i_im:.2f}", (x, y))
        bar = pg.Rect(x + 110, y + 3, self.panel_w - 146, lh - 10)
        pg.draw.rect(screen, COLOURS["button_off"], bar)
        pg.draw.rect(
            screen,
            COLOURS["f_h"],
            pg.Rect(bar.x, bar.y, int(bar.w * max(0.0, min(1.0, info.i_im))), bar.h),
        )
        y += lh
        if info.belief:
            from cocarry.params import HYPOTHESES

            short = {"none": "none", "route_not_allowed": "not allowed",
                     "narrow_passage": "narrow", "take_control": "control"}  # fmt: skip
            text = "  ".join(
                f"{short[h]} {b:.2f}" for h, b in zip(HYPOTHESES, info.belief, strict=True)
            )
            self._text(screen, "inferred: " + text, (x, y), font=self.small)
            self._log("belief", (x, y), COLOURS["text"], belief=list(info.belief))
            y += lh - 4
        f_max = self.loaded.cycle_params.force.f_max_N
        for key, label, f in (
            ("f_e", "F_E", info.f_env),
            ("f_h", "f_h", info.f_h),
            ("f_des", "F_Des", info.f_des),
        ):
            pg.draw.line(screen, COLOURS[key], (x, y + lh // 2 - 2), (x + 28, y + lh // 2 - 2), 4)
            self._text(
                screen,
                f"{label}  {math.hypot(*f):5.1f} N  (arrow 1 m = {f_max:.0f} N)",
                (x + 36, y),
                font=self.small,
            )
            y += lh - 4
        y += 6
        mapping = self.loaded.cycle_params.intention.buttons
        label = "buttons" if s.buttons_enabled else "buttons (off in this scenario)"
        self._text(screen, label, (x, y))
        y += lh
        held = ep.action.buttons if ep.action is not None else (False,) * 5
        pressed = game.inputs.buttons
        for i in range(5):
            kind = mapping[i] if i < len(mapping) else None
            on = bool(held[i]) if i < len(held) else False
            colour = COLOURS["button_on"] if on else COLOURS["button_off"]
            if not s.buttons_enabled and pressed[i]:
                colour = (240, 170, 170)
            pg.draw.rect(screen, colour, pg.Rect(x, y, lh - 4, lh - 4))
            self._text(screen, str(i + 1), (x + 5, y + 2), font=self.small)
            self._text(screen, kind.value if kind else "—", (x + lh + 2, y + 2), font=self.small)
            self._log(f"button_{i + 1}", (x + 3, y + 3), colour, on=on)
            y += lh - 2
        y += 6
        self._text(screen, "intentions", (x, y))
        y += lh
        if not info.intentions:
            self._text(screen, "none", (x + 8, y), COLOURS["muted"], self.small)
            y += lh - 4
        for intention in info.intentions:
            left = intention.remaining_s(info.t)
            lasts = f"{left:.1f} s left" if math.isfinite(left) else "until its sub-goal"
            self._text(
                screen,
                f"{intention.kind.value}: {lasts}",
                (x + 8, y),
                font=self.small,
            )
            y += lh - 4
        y += 6
        reason = ep.command.reason if ep.command is not None else ""
        stop = info.fault or (reason if reason.startswith("collision monitor") else "")
        if stop:
            self._text(screen, f"safety: {stop}"[:48], (x, y), COLOURS["stop"], self.small)
            self._log("safety", (x, y), COLOURS["stop"], text=stop)
        y += lh
        self._text(screen, "events", (x, y))
        y += lh
        for e in ep.result.events[-5:]:
            self._text(
                screen,
                f"{e['t']:5.1f} {e['source']}: {e['text']}"[:44],
                (x + 4, y),
                COLOURS["muted"],
                self.small,
            )
            y += lh - 6
        self._text(screen, "H: help", (x, h - lh), COLOURS["muted"], self.small)

    def _help(self, screen) -> None:
        pg = self.pg
        lines = [
            "You hold the far end of the bar.",
            "Mouse: drag with the left button to pull the hand there",
            "W A S D / arrows: walk (otherwise you keep your place)",
            "1 – 5: the handle's buttons",
            "Space: pause    R: restart    Esc: quit    H: this help",
            "A gamepad: left stick walks, right stick pulls, buttons 1–5",
        ]
        w = int(self.size[0] * 0.55)
        lh = self.line_h + 8
        box = pg.Rect(30, 30, w, lh * (len(lines) + 1))
        overlay = pg.Surface(box.size, pg.SRCALPHA)
        overlay.fill((255, 255, 255, 235))
        screen.blit(overlay, box.topleft)
        pg.draw.rect(screen, COLOURS["text"], box, 2)
        for k, line in enumerate(lines):
            self._text(screen, line, (box.x + 12, box.y + 10 + k * lh))
        self._log("help", box.center, (255, 255, 255))

    def _banner(self, screen, text: str) -> None:
        surf = self.big.render(text, True, (255, 255, 255))
        w, _ = self.size
        box = surf.get_rect()
        box.inflate_ip(24, 12)
        box.center = ((w - self.panel_w) // 2, 24)
        self.pg.draw.rect(screen, (40, 40, 40), box)
        screen.blit(surf, surf.get_rect(center=box.center))
        self._log("banner", box.center, (40, 40, 40), text=text)
