"""Figures with matplotlib, drawn from results only (never while stepping): an episode's
animation (``--gif``), a scenario's layout, and the map they share; the sweep's and the
inference's figures save through :func:`save_figure`. ``trajectory.png`` and the run's
figures are drawn with Pillow (:mod:`cocarry.experiments.reports.picture`,
:mod:`cocarry.experiments.reports.run_figures`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Rectangle
from matplotlib.patches import Polygon as PolygonPatch

if TYPE_CHECKING:
    from cocarry.experiments.episode.result import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario


def save_figure(fig: plt.Figure, path: Path, dpi: int = 110) -> None:
    """Save through a temporary file, so a half-drawn figure never replaces a good one."""
    from cocarry.files import staged

    try:
        with staged(path, suffix=path.suffix) as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)


def draw_map(ax: plt.Axes, loaded: LoadedScenario) -> None:
    """Arena, obstacles, signs with their forbidden regions, passages and the goal."""
    s = loaded.scenario
    x0, y0, x1, y1 = s.bounds()
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=2, ec="black"))
    for poly in loaded.obstacles.polygons:
        ax.add_patch(
            PolygonPatch(np.asarray(poly.exterior.coords), fc="#5f5f5f", ec="black", lw=0.8)
        )
    for i, sign in enumerate(loaded.signs):
        ax.add_patch(
            PolygonPatch(
                np.asarray(sign.forbidden.exterior.coords),
                fc="#ff000018",
                ec="#d00000",
                lw=0.8,
                ls="--",
                hatch="//",
            )
        )
        ax.plot(*sign.position, marker="^", ms=11, color="#d00000", mec="black", zorder=6)
        ax.add_patch(
            Circle(sign.position, sign.sight_range_m, fill=False, ec="#d0000066", lw=0.7, ls=":")
        )
        ax.annotate(
            f"sign {i + 1}",
            sign.position,
            textcoords="offset points",
            xytext=(6, 6),
            fontsize=8,
            color="#a00000",
        )
    for passage in loaded.passages:
        ax.add_patch(
            PolygonPatch(
                np.asarray(passage.region.exterior.coords),
                fill=False,
                ec="#ff7f00",
                lw=1.2,
                ls="--",
            )
        )
    ax.plot(*s.goal, marker="*", ms=16, color="gold", mec="black", zorder=6)
    ax.set_xlim(x0 - 0.2, x1 + 0.2)
    ax.set_ylim(y0 - 0.2, y1 + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def force_arrow(row: dict, name: str) -> tuple[float, float]:
    """A C-frame force of a trace row, in the map frame."""
    th = row["robot_theta"]
    fx, fy = row[f"{name}_x"], row[f"{name}_y"]
    return fx * math.cos(th) - fy * math.sin(th), fx * math.sin(th) + fy * math.cos(th)


def animation_gif(result: EpisodeResult, loaded: LoadedScenario, path: Path, fps: int = 8) -> None:
    """An animation of the episode with the force arrows F_E, f_h and F_Des (normalised)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    g = loaded.cycle_params.geometry
    f_max = loaded.cycle_params.force.f_max_N
    t = result.column("t")
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.01
    step = max(1, round(1.0 / (fps * dt)))
    frames = list(range(0, len(result.trace), step))
    fig, ax = plt.subplots(figsize=(7, 6.2))
    draw_map(ax, loaded)
    (bar,) = ax.plot([], [], color="#444444", lw=3)
    robot = Circle((0, 0), g.robot_radius_m, fc="#cccccc", ec="black")
    human = Circle((0, 0), g.human_radius_m, fc="#f4c69a", ec="#b15928")
    ax.add_patch(robot)
    ax.add_patch(human)
    scale = 1.0 / f_max  # an arrow of f_max is 1 m long
    arrows = {
        name: ax.quiver(
            [0],
            [0],
            [0],
            [0],
            color=colour,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.006,
            label=label,
        )
        for name, colour, label in (
            ("f_env", "#1f78b4", "F_E (environment)"),
            ("f_h", "#e31a1c", "f_h (person)"),
            ("f_des", "#33a02c", "F_Des (desired)"),
        )
    }
    ax.legend(  # below the arena, never over it
        loc="upper center",
        bbox_to_anchor=(0.5, -0.1),
        ncols=3,
        fontsize=7,
        title=f"arrow of 1 m = {f_max:.0f} N",
        title_fontsize=7,
    )
    fig.subplots_adjust(bottom=0.2)
    title = ax.set_title("")

    def update(i: int):
        row = result.trace[i]
        bar.set_data([row["grasp_x"], row["handle_x"]], [row["grasp_y"], row["handle_y"]])
        robot.center = (row["robot_x"], row["robot_y"])
        human.center = (row["human_x"], row["human_y"])
        for name, quiver in arrows.items():
            fx, fy = force_arrow(row, name)
            quiver.set_offsets([[row["c_x"], row["c_y"]]])
            quiver.set_UVC([fx * scale], [fy * scale])
        title.set_text(
            f"{result.scenario} · {result.human} · t = {row['t']:.1f} s · human {row['role_human']}"
        )
        return [bar, robot, human, title, *arrows.values()]

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=70)
    plt.close(fig)


def frame_rgb(
    loaded: LoadedScenario, state, row: dict | None, size: tuple[int, int] = (640, 480)
) -> np.ndarray:
    """One tick drawn as an RGB array (H, W, 3) of ``size`` (W, H) pixels: the map, the
    pair from the world ``state`` and, with the tick's trace ``row``, the force arrows."""
    g = loaded.cycle_params.geometry
    f_max = loaded.cycle_params.force.f_max_N
    dpi = 80
    fig, ax = plt.subplots(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    draw_map(ax, loaded)
    ax.plot(
        [state.grasp[0], state.handle[0]], [state.grasp[1], state.handle[1]], color="#444444", lw=3
    )
    ax.add_patch(Circle((state.robot.x, state.robot.y), g.robot_radius_m, fc="#cccccc", ec="k"))
    ax.add_patch(
        Circle((state.human.x, state.human.y), g.human_radius_m, fc="#f4c69a", ec="#b15928")
    )
    if row is not None:
        for name, colour in (("f_env", "#1f78b4"), ("f_h", "#e31a1c"), ("f_des", "#33a02c")):
            fx, fy = force_arrow(row, name)
            ax.arrow(
                row["c_x"],
                row["c_y"],
                fx / f_max,
                fy / f_max,
                color=colour,
                width=0.02,
                length_includes_head=True,
            )
        ax.set_title(f"t = {row['t']:.2f} s · human {row['role_human']}", fontsize=9)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.92)
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image


def layout_figure(loaded: LoadedScenario, path: Path) -> None:
    """A scenario's layout: the map, what only the person knows, the pair at its start."""
    g = loaded.cycle_params.geometry
    s = loaded.scenario
    fig, ax = plt.subplots(figsize=(6.5, 5))
    draw_map(ax, loaded)
    x, y, th = s.start.robot
    yaw = th + g.bar_yaw(loaded.formation)
    c, sn = math.cos(th), math.sin(th)
    gx, gy = x + c * g.grasp_x_m - sn * g.grasp_y_m, y + sn * g.grasp_x_m + c * g.grasp_y_m
    hx, hy = gx + g.bar_length_m * math.cos(yaw), gy + g.bar_length_m * math.sin(yaw)
    ax.plot([gx, hx], [gy, hy], color="#444444", lw=3)
    ax.add_patch(Circle((x, y), g.robot_radius_m, fc="#cccccc", ec="black"))
    ax.arrow(x, y, 0.4 * c, 0.4 * sn, head_width=0.1, color="black")
    ax.add_patch(
        Circle(
            (hx + 0.1 * math.cos(yaw) - 0.15 * c, hy + 0.1 * math.sin(yaw) - 0.15 * sn),
            g.human_radius_m,
            fc="#f4c69a",
            ec="#b15928",
        )
    )
    buttons = "buttons enabled" if s.buttons_enabled else "buttons disabled"
    ax.set_title(f"{s.name}: robot {s.robot_mode}, {buttons}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def inference_figure(section: dict[str, Any], path: Path) -> None:
    """Effort and time from the sign to the replan, per volunteer, in the three conditions."""

    labels = {
        "map3_paper": "map 3 (paper: no buttons)",
        "map3_inferred": "map 3, inferred",
        "map4_buttons": "map 4, buttons",
    }
    colours = {"map3_paper": "#e31a1c", "map3_inferred": "#1f78b4", "map4_buttons": "#33a02c"}
    volunteers = list(section["per_volunteer"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, measure, unit in (
        (axes[0], "effort_sign_to_replan_Ns", "∫|f_h| dt from the sign to the replan (N·s)"),
        (axes[1], "sign_to_replan_s", "time from the sign to the replan (s)"),
    ):
        x = np.arange(len(volunteers))
        for k, cond in enumerate(labels):
            means = [section["per_volunteer"][h][cond][measure] for h in volunteers]
            ax.bar(
                x + (k - 1) * 0.27,
                [m if m is not None else 0 for m in means],
                0.25,
                color=colours[cond],
                label=labels[cond],
            )
            for i, h in enumerate(volunteers):
                values = [
                    r[cond][measure]
                    for r in section["rows"]
                    if r["human"] == h and r[cond] is not None and r[cond][measure] is not None
                ]
                ax.plot([i + (k - 1) * 0.27] * len(values), values, "k.", ms=3)
        ax.set_xticks(x, volunteers)
        ax.set_ylabel(unit)
    axes[0].legend(fontsize=8)
    fig.suptitle("Inferring the unpressed intention (bars: means; dots: seeds)")
    fig.tight_layout()
    save_figure(fig, path)
