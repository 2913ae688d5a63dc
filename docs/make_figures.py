"""Draw the built-in scenarios' layouts into docs/scenarios/ (run from the repository root)."""

from pathlib import Path

from cocarry.experiments.reports.figures import layout_figure
from cocarry.scenarios import BUILTIN, load_scenario

if __name__ == "__main__":
    out = Path(__file__).parent / "scenarios"
    out.mkdir(exist_ok=True)
    for name in BUILTIN:
        layout_figure(load_scenario(name), out / f"{name}.png")
        print(out / f"{name}.png")
