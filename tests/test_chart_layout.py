"""The report's line charts fit their data and keep the legend off the curves (chart_layout)."""

import numpy as np

from cartilage_fem.studies.indentation_report import chart_layout

SIZE = (900, 650)


def legend_box(layout, curves):
    """The legend's box in data coordinates, by the same pixel estimate as chart_layout."""
    from cartilage_fem.studies import indentation_report as report

    (x_lo, x_hi), (y_lo, y_hi), (vertical, horizontal) = layout
    label = max(len(c[0]) for c in curves)
    width = (label * report.LEGEND_CHAR + report.LEGEND_SAMPLE) / (SIZE[0] - report.PLOT_MARGINS[0])
    height = (len(curves) * report.LEGEND_ROW + report.LEGEND_FRAME) / (SIZE[1] - report.PLOT_MARGINS[1])
    u = (x_hi - width * (x_hi - x_lo), x_hi) if horizontal == "right" else (x_lo, x_lo + width * (x_hi - x_lo))
    v = (y_hi - height * (y_hi - y_lo), y_hi) if vertical == "top" else (y_lo, y_lo + height * (y_hi - y_lo))
    return u, v


def test_curves_rising_to_the_top_right_put_the_legend_top_left():
    # the meshes_q1q1 case: curves from 0 at the left to their maximum at the right end
    x = np.linspace(1, 30, 100)
    curves = [(f"r{k}, 120 mm/min", x, (60 + 5 * k) * (x / 30) ** 2) for k in range(7)]
    layout = chart_layout(curves, SIZE)
    (x_lo, x_hi), (y_lo, y_hi), corner = layout
    assert corner == ("top", "left")
    assert x_lo <= 1 and x_hi >= 30 and y_lo == 0.0 and y_hi >= 90  # all data inside (max 90)
    (u0, u1), (v0, v1) = legend_box(layout, curves)
    for _, cx, cy in curves:
        assert not np.any((cx >= u0) & (cx <= u1) & (cy >= v0) & (cy <= v1))


def test_curves_in_every_corner_make_room_above_them():
    x = np.linspace(0, 1, 200)
    edges = np.abs(x - 0.5) >= 0.4
    curves = [("a", x, np.where(edges, 1.0, 0.0)), ("b", x, np.where(edges, 0.0, 1.0))]
    layout = chart_layout(curves, SIZE)
    _, (y_lo, y_hi), corner = layout
    assert corner == ("top", "right")
    (u0, u1), (v0, v1) = legend_box(layout, curves)
    assert v0 > 1.0 and y_hi > 1.0 and y_lo <= 0.0  # the box above every curve, the data inside
