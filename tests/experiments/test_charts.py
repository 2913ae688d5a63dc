"""Charts drawn with Pillow: round ticks, the data's place in pixels, and what is drawn
where."""

import pytest

from cocarry.experiments.reports.charts import Chart, nice_ticks
from cocarry.experiments.reports.drawing import SUPERSAMPLE, rgba, sheet


@pytest.mark.parametrize(
    ("low", "high", "ticks"),
    [
        (0, 100, [0, 20, 40, 60, 80, 100]),  # span/6 = 16.7: a step of 20
        (0, 25.3, [0, 5, 10, 15, 20, 25]),  # 4.2: 5
        (0, 1.05 * 31.4, [0, 10, 20, 30]),  # 5.5: a step of 5 takes 6.6 intervals, over 6
        (0, 0.9, [0, 0.2, 0.4, 0.6, 0.8]),  # 0.15: 0.2
        (-3, 3, [-3, -2, -1, 0, 1, 2, 3]),  # 1: 1
        (0, 12, [0, 2, 4, 6, 8, 10, 12]),  # 2: 2
        (0, 15, [0, 2.5, 5, 7.5, 10, 12.5, 15]),  # 2.5: 2.5
        (4, 4, [4]),  # no span: the one value
    ],
)
def test_ticks_are_round_steps_within_the_range(low, high, ticks):
    assert nice_ticks(low, high) == pytest.approx(ticks)


def test_data_lands_where_its_scale_puts_it_and_a_reversed_range_turns_the_axis():
    chart = Chart((0.0, 10.0), (0.0, 100.0), plot_size=(200, 100), left=50)
    x0, y0, x1, y1 = chart.plot
    assert (x1 - x0, y1 - y0) == (SUPERSAMPLE * 200, SUPERSAMPLE * 100)
    assert chart.px(0, 0) == (x0, y1)  # lower left
    assert chart.px(10, 100) == (x1, y0)
    assert chart.px(2.5, 75) == (x0 + 0.25 * (x1 - x0), y1 - 0.75 * (y1 - y0))
    rows = Chart((0.0, 1.0), (3.0, 0.0), plot_size=(100, 60))  # row 0 on top
    assert rows.px(0, 0)[1] == rows.plot[1] and rows.px(0, 3)[1] == rows.plot[3]


def test_a_range_of_no_width_is_drawn_one_unit_wide():
    chart = Chart((0.0, 0.0), (5.0, 5.0), plot_size=(100, 60))  # one tick, a constant
    assert chart.x_range == (0.0, 1.0) and chart.y_range == (5.0, 6.0)
    assert chart.px(0.0, 5.0) == (chart.plot[0], chart.plot[3])
    chart.axes("time (s)", "|f_h| (N)")
    chart.line([(0.0, 5.0), (0.0, 5.0)], "#000000")


def test_a_bar_fills_its_share_and_the_rest_stays_white():
    chart = Chart((-0.5, 0.5), (0.0, 100.0), plot_size=(100, 200))
    chart.bar(0.0, 0.8, 0.0, 25.0, "#e31a1c")
    image = chart.image

    def at(x, y):
        return image.getpixel(tuple(round(v) for v in chart.px(x, y)))

    assert at(0.0, 10.0) == rgba("#e31a1c")[:3]  # inside the bar
    assert at(0.0, 40.0) == (255, 255, 255)  # above it
    assert at(0.45, 10.0) == (255, 255, 255)  # beside it: the bar is 0.8 wide


def test_panels_are_put_side_by_side_under_the_title():
    a = Chart((0, 1), (0, 1), plot_size=(100, 80))
    b = Chart((0, 1), (0, 1), plot_size=(100, 80), legend_px=50)
    page = sheet([a, b], cols=2, title="two panels")
    assert page.image.width == a.image.width + b.image.width
    assert page.image.height > max(a.image.height, b.image.height)
    three = sheet([a, a, a], cols=2, title="two rows")
    assert three.image.width == 2 * a.image.width
    assert three.image.height > 2 * a.image.height
