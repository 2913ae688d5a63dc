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


DPI = 110  # the figures' resolution: text sizes below are the Pillow figures' pixels


def use_style(dpi: int = DPI) -> None:
    """matplotlib's text as the Pillow figures' (:mod:`.drawing`): DejaVu Sans, in the
    sizes of :data:`~cocarry.experiments.reports.drawing.TEXT_PX` at ``dpi``."""
    from cocarry.experiments.reports.drawing import TEXT_PX

    pt = 72.0 / dpi
    plt.rcParams.update({
        "font.family": "DejaVu Sans",
        "font.size": TEXT_PX["tick"] * pt,
        "axes.titlesize": TEXT_PX["panel"] * pt,
        "axes.labelsize": TEXT_PX["axis"] * pt,
        "xtick.labelsize": TEXT_PX["tick"] * pt,
        "ytick.labelsize": TEXT_PX["tick"] * pt,
        "legend.fontsize": TEXT_PX["legend"] * pt,
        "legend.title_fontsize": TEXT_PX["legend"] * pt,
        "figure.titlesize": TEXT_PX["title"] * pt,
    })  # fmt: skip


use_style()


def figure_notes(fig: plt.Figure) -> dict:
    """What a matplotlib figure says, as :attr:`.drawing.Drawing.notes` holds it: its
    title, each axes' names, its legends' texts, and the marks its legends name (the
    artists drawn with a label)."""
    from cocarry.experiments.reports.drawing import empty_notes

    notes = empty_notes()
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    notes["title"] = title or next((ax.get_title() for ax in fig.axes if ax.get_title()), "")
    for ax in fig.axes:
        notes["axes"].append({"x": ax.get_xlabel(), "y": ax.get_ylabel()})
        legends = [ax.get_legend()] if ax.get_legend() is not None else []
        for legend in legends:
            notes["legend"] += [t.get_text() for t in legend.get_texts()]
        for artist in [*ax.lines, *ax.patches, *ax.collections, *ax.containers]:
            label = artist.get_label()
            if label and not label.startswith("_") and label not in notes["marks"]:
                notes["marks"].append(label)
    for legend in fig.legends:
        notes["legend"] += [t.get_text() for t in legend.get_texts()]
    return notes


def save_figure(fig: plt.Figure, path: Path, dpi: int = DPI) -> None:
    """Save through a temporary file, so a half-drawn figure never replaces a good one;
    the figure's notes (:func:`figure_notes`) go into the PNG as the Pillow figures' do."""
    from cocarry.files import staged

    try:
        with staged(path, suffix=path.suffix) as tmp:
            write_png(fig, tmp, dpi)
    finally:
        plt.close(fig)


def write_png(fig: plt.Figure, path: Path, dpi: int = DPI, tight: bool = False) -> None:
    """``fig`` as a PNG at ``path`` (a path the caller stages), its notes in it; ``tight``:
    cropped to what is drawn (a legend outside the axes included)."""
    import json

    from cocarry.experiments.reports.drawing import NOTES_KEY

    notes = json.dumps(figure_notes(fig), ensure_ascii=False)
    fig.savefig(path, dpi=dpi, format="png", metadata={NOTES_KEY: notes},
                bbox_inches="tight" if tight else None)  # fmt: skip


def draw_map(ax: plt.Axes, loaded: LoadedScenario) -> None:
    """Arena, obstacles, signs with their forbidden regions, passages and the goal, each
    kind labelled once for the legend as the Pillow pictures name it."""
    s = loaded.scenario
    x0, y0, x1, y1 = s.bounds()
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=2, ec="black"))
    for k, poly in enumerate(loaded.obstacles.polygons):
        ax.add_patch(PolygonPatch(np.asarray(poly.exterior.coords), fc="#5f5f5f", ec="black",
                                  lw=0.8, label="_" if k else "obstacle"))  # fmt: skip
    for i, sign in enumerate(loaded.signs):
        first = i == 0
        closed = "the region it closes" if first else "_"
        region = np.asarray(sign.forbidden.exterior.coords)
        ax.add_patch(PolygonPatch(region, fc="#ff000018", ec="#d00000", lw=0.8, ls="--",
                                  hatch="//", label=closed))  # fmt: skip
        ax.plot(*sign.position, marker="^", ms=11, color="#d00000", mec="black", zorder=6,
                ls="none", label="sign (only the person reads it)" if first else "_")  # fmt: skip
        sight = "where it can be read" if first else "_"
        ax.add_patch(Circle(sign.position, sign.sight_range_m, fill=False, ec="#d0000066",
                            lw=0.7, ls=":", label=sight))  # fmt: skip
        ax.annotate(
            f"sign {i + 1}",
            sign.position,
            textcoords="offset points",
            xytext=(6, 6),
            color="#a00000",
        )
    for k, passage in enumerate(loaded.passages):
        ax.add_patch(PolygonPatch(np.asarray(passage.region.exterior.coords), fill=False,
                                  ec="#ff7f00", lw=1.2, ls="--",
                                  label="_" if k else "narrow passage"))  # fmt: skip
    ax.plot(*s.goal, marker="*", ms=16, color="gold", mec="black", zorder=6, ls="none",
            label="goal")  # fmt: skip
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
    from matplotlib.animation import PillowWriter

    fig, anim = animation_figure(result, loaded, fps)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=DPI)
    plt.close(fig)


def animation_figure(result: EpisodeResult, loaded: LoadedScenario, fps: int = 8):
    """The animation's figure and its ``FuncAnimation`` (:func:`animation_gif` saves it)."""
    from matplotlib.animation import FuncAnimation

    g = loaded.cycle_params.geometry
    f_max = loaded.cycle_params.force.f_max_N
    t = result.column("t")
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.01
    step = max(1, round(1.0 / (fps * dt)))
    frames = list(range(0, len(result.trace), step))
    fig, ax = plt.subplots(figsize=(6.8, 6.6))
    draw_map(ax, loaded)
    (bar,) = ax.plot([], [], color="#444444", lw=3, label="bar")
    robot = Circle((0, 0), g.robot_radius_m, fc="#cccccc", ec="black", label="robot")
    human = Circle((0, 0), g.human_radius_m, fc="#f4c69a", ec="#b15928", label="person")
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
        title=f"arrow of 1 m = {f_max:.0f} N",
    )
    fig.subplots_adjust(bottom=0.3)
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

    return fig, FuncAnimation(fig, update, frames=frames, blit=False)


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
        ax.set_title(f"t = {row['t']:.2f} s · human {row['role_human']}")
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.92)
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image


def layout_figure(loaded: LoadedScenario, path: Path, no_room: float | None = None) -> None:
    """A scenario's layout: the map, what only the person knows, the pair at its start;
    with ``no_room`` (m), shaded where the planner's grid has less clearance than that
    (where a pair needing it cannot be: what blocks a formation with no route)."""
    g = loaded.cycle_params.geometry
    s = loaded.scenario
    fig, ax = plt.subplots(figsize=(8.5, 5))
    draw_map(ax, loaded)
    if no_room is not None:
        grid = loaded.grid
        rows, cols = grid.shape
        res = grid.resolution_m
        shade = np.where(grid.clearance_m < no_room, 1.0, np.nan)
        extent = (grid.x0, grid.x0 + cols * res, grid.y0, grid.y0 + rows * res)
        ax.imshow(shade, origin="lower", extent=extent, cmap="Blues", vmin=0, vmax=2.5,
                  alpha=0.45, interpolation="nearest", zorder=1)  # fmt: skip
        label = f"under {no_room:.2f} m from an obstacle: no room"
        ax.add_patch(Rectangle((0, 0), 0, 0, fc=plt.get_cmap("Blues")(0.4), alpha=0.45,
                               label=label))  # fmt: skip
    x, y, th = s.start.robot
    yaw = th + g.bar_yaw(loaded.formation)
    c, sn = math.cos(th), math.sin(th)
    gx, gy = x + c * g.grasp_x_m - sn * g.grasp_y_m, y + sn * g.grasp_x_m + c * g.grasp_y_m
    hx, hy = gx + g.bar_length_m * math.cos(yaw), gy + g.bar_length_m * math.sin(yaw)
    ax.plot([gx, hx], [gy, hy], color="#444444", lw=3, label="bar")
    ax.add_patch(Circle((x, y), g.robot_radius_m, fc="#cccccc", ec="black",
                        label="robot (the arrow: its heading)"))  # fmt: skip
    ax.arrow(x, y, 0.4 * c, 0.4 * sn, head_width=0.1, color="black")
    ax.add_patch(
        Circle(
            (hx + 0.1 * math.cos(yaw) - 0.15 * c, hy + 0.1 * math.sin(yaw) - 0.15 * sn),
            g.human_radius_m,
            fc="#f4c69a",
            ec="#b15928",
            label="person",
        )
    )
    buttons = "buttons enabled" if s.buttons_enabled else "buttons disabled"
    ax.set_title(f"{s.name}: robot {s.robot_mode}, {buttons}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    try:
        write_png(fig, path, dpi=80, tight=True)  # the caller stages the path
    finally:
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
                first = k == 0 and i == 0
                ax.plot([i + (k - 1) * 0.27] * len(values), values, "k.", ms=3,
                        label="one seed" if first else "_")  # fmt: skip
        ax.set_xticks(x, volunteers)
        ax.set_ylabel(unit)
    axes[0].legend()
    fig.suptitle("Inferring the unpressed intention (bars: means; dots: seeds)")
    fig.tight_layout()
    save_figure(fig, path)
