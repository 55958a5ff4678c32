"""How a `ScenarioResult`'s series become rerun entities, colours and the default blueprint.

Series → entities: a key ``<group>/<quantity>/<source>[/<variant>]`` is one column of the
multi-series ``Scalars`` entity ``<key minus its last component>`` (one time column per
entity): ``force/x/EIFS/constant`` → column ``EIFS/constant`` of ``force/x/EIFS``;
``q/beta/true`` → column ``true`` of ``q/beta``. Exceptions:

- ``error/<x|y|z>/<label>`` is not recorded when ``force/<axis>/<label>`` and
  ``force/<axis>/true`` are (the error is estimate − truth);
- an *outlier* observer label (force error ``mean|F̂ − F|`` of any axis above
  ``OUTLIER_RATIO`` × the true force's peak norm, at least ``OUTLIER_FLOOR_N``: the
  measured-Lc modes) goes to ``<group>/<quantity>/outliers`` (``force/x/outliers``,
  ``error/norm/outliers``), recorded but out of the default views;
- columns of one entity that are exactly equal are recorded once, their names joined
  with " = " (IFS ignores the Lc mode).

Default blueprint: the robot (3D, Z up, camera framing the whole robot) above the run
summary (markdown: tables, headline numbers); beside them one tab per estimator (Fx, Fy,
Fz: truth and every non-outlier Lc mode; |ΔF|), then one tab per other group (q, tensions…).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

__all__ = ["SeriesEntity", "series_entities", "outlier_labels", "color_for", "default_blueprint",
           "camera", "OUTLIERS", "OUTLIER_RATIO", "OUTLIER_FLOOR_N", "WORLD", "SUMMARY", "AXES"]

WORLD = "world"
SUMMARY = "summary"
AXES = ("x", "y", "z")
OUTLIER_RATIO = 10.0
OUTLIER_FLOOR_N = 0.1
OUTLIERS = "outliers"

# hue per source / Lc mode; an estimator and an axis shade it
_HUES = {
    "true": (225, 45, 45), "constant": (66, 133, 244), "model": (255, 152, 0),
    "oracle": (52, 190, 83), "measured": (186, 85, 211), "real-time": (0, 188, 212),
    "analytic": (140, 140, 140), "formula": (30, 170, 170),
}
_ESTIMATOR_SHADE = {"IFS": 0.7, "EIFS": 1.0, "EFOGM": 0.85}
_AXIS_SHADE = {"x": 1.0, "y": 0.82, "z": 0.66}
_VIEW_NAMES = {"q/beta": "β (rad)", "q/gamma": "γ (rad)", "q/Lc": "Lc (m)",
               "tension/1": "cable 1 tension (N)", "tension/2": "cable 2 tension (N)",
               "tension/3": "cable 3 tension (N)", "model/beta": "model β (rad)", "model/Lc": "model Lc (m)"}
_ACTIVE_TAB = ("EFOGM", "EIFS")  # shown first when present: the paper's proposed observers
_TAB_NAMES = {"q": "q = β, γ, Lc", "tension": "tensions", "model": "model"}


def color_for(label: str, axis: str | None = None) -> tuple[int, int, int]:
    """Stable RGB for a series label (``"true"``, ``"EIFS/constant"``, ``"IFS"``), shaded
    per estimator and per force axis so x, y and z of one estimator differ."""
    parts = label.split("/")
    hue = next((_HUES[p] for p in reversed(parts) if p in _HUES), None)
    if hue is None:
        h = zlib.crc32(parts[0].encode())
        hue = (70 + h % 170, 70 + (h >> 8) % 170, 70 + (h >> 16) % 170)
    shade = next((_ESTIMATOR_SHADE[p] for p in parts if p in _ESTIMATOR_SHADE), 1.0)
    shade *= _AXIS_SHADE.get(axis, 1.0)
    return tuple(int(round(c * shade)) for c in hue)


@dataclass(frozen=True)
class SeriesEntity:
    """One multi-series ``Scalars`` entity.

    Attributes:
        path: entity path, e.g. ``force/x/EIFS``.
        keys: the ``ScenarioResult.series`` key of each column.
        names: legend name of each column.
        colors: RGB of each column.
        widths: line width of each column (ui points; the truth drawn thicker).
        outlier: kept out of the default views.
    """

    path: str
    keys: tuple[str, ...]
    names: tuple[str, ...]
    colors: tuple[tuple[int, int, int], ...]
    widths: tuple[float, ...] = ()
    outlier: bool = False


def _label(parts: list[str]) -> str:
    return "/".join(parts[2:]) if len(parts) >= 3 else parts[-1]


def outlier_labels(series: dict) -> set[str]:
    """Observer labels whose force error is orders above the signal (see module doc)."""
    true = [series.get(f"force/{a}/true") for a in AXES]
    if any(t is None for t in true):
        return set()
    peak = max(float(np.max(np.linalg.norm(np.column_stack(true), axis=1), initial=0.0)), OUTLIER_FLOOR_N)
    out = set()
    for key, values in series.items():
        parts = key.split("/")
        if len(parts) >= 3 and parts[0] == "force" and parts[1] in AXES and parts[2] != "true":
            err = float(np.mean(np.abs(np.asarray(values) - true[AXES.index(parts[1])])))
            if not err <= OUTLIER_RATIO * peak:  # NaN counts as an outlier
                out.add(_label(parts))
    return out


def _redundant(key: str, series: dict) -> bool:
    parts = key.split("/")
    return (len(parts) >= 3 and parts[0] == "error" and parts[1] in AXES
            and f"force/{parts[1]}/{_label(parts)}" in series and f"force/{parts[1]}/true" in series)


def series_entities(series: dict) -> list[SeriesEntity]:
    """The entities recording ``series`` ({key: (N,) array}), in first-key order."""
    outliers = outlier_labels(series)
    columns: dict[tuple[str, bool], list[str]] = {}
    for key in series:
        if _redundant(key, series):
            continue
        parts = key.split("/")
        outlier = len(parts) >= 3 and parts[0] in ("force", "error") and _label(parts) in outliers
        path = (f"{parts[0]}/{parts[1]}/{OUTLIERS}" if outlier
                else key if len(parts) == 1 else "/".join(parts[:-1]))
        columns.setdefault((path, outlier), []).append(key)
    entities = []
    for (path, outlier), keys in columns.items():
        kept: list[list[str]] = []
        for key in keys:
            same = next((g for g in kept if np.array_equal(series[g[0]], series[key])), None)
            (same.append(key) if same is not None else kept.append([key]))
        parts0 = path.split("/")
        axis = parts0[1] if len(parts0) > 1 and parts0[0] in ("force", "error") and parts0[1] in AXES else None
        names = tuple(" = ".join(_label(k.split("/")) for k in g) for g in kept)
        colors = tuple(color_for(_label(g[0].split("/")), axis) for g in kept)
        widths = tuple(2.5 if name == "true" else 1.5 for name in names)
        entities.append(SeriesEntity(path, tuple(g[0] for g in kept), names, colors, widths, outlier))
    return entities


def camera(length: float) -> tuple[np.ndarray, np.ndarray]:
    """Eye position and look target (m) framing a robot of backbone length ``length`` m
    standing on the base at the origin (z up), its cables' weights below and any bend."""
    target = np.array([0.2, 0.0, 0.4]) * length
    eye = target + 1.9 * length * np.array([0.35, -0.9, 0.25])
    return eye, target


def _estimator_tabs(entities, rrb) -> list:
    paths = {e.path for e in entities if not e.outlier}
    estimators = []
    for p in paths:
        parts = p.split("/")
        if parts[0] == "force" and len(parts) == 3:
            estimators.append(parts[2])
        if parts[:2] == ["error", "norm"] and len(parts) == 3:
            estimators.append(parts[2])
    order = {p: i for i, p in enumerate(e.path for e in entities)}
    estimators = sorted(set(estimators), key=lambda s: min(order.get(f"force/x/{s}", 1e9),
                                                           order.get(f"error/norm/{s}", 1e9)))
    tabs = []
    legend = rrb.PlotLegend(corner=rrb.Corner2D.LeftTop)
    for est in estimators:
        views = [rrb.TimeSeriesView(name=f"{est}: F{a} true vs estimated (N)", plot_legend=legend,
                                    contents=[f"/force/{a}", f"/force/{a}/{est}"])
                 for a in AXES if f"force/{a}/{est}" in paths]
        if f"error/norm/{est}" in paths:
            views.append(rrb.TimeSeriesView(name=f"{est}: |ΔF| = |F̂ − F| (N)", plot_legend=legend,
                                            contents=[f"/error/norm/{est}"]))
        tabs.append(rrb.Grid(*views, name=est, grid_columns=2))
    return tabs


def default_blueprint(entities=(), *, robot_length: float = 0.4):
    """The default layout (module doc) for ``entities`` (``series_entities(...)``); with
    no entities only the robot and the summary (the live view while the twin runs)."""
    import rerun.blueprint as rrb

    eye, target = camera(robot_length)
    robot = rrb.Spatial3DView(origin=WORLD, name="robot",
                              eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=[0, 0, 1]),
                              line_grid=rrb.LineGrid3D(visible=True, spacing=0.1))
    left = rrb.Vertical(robot, rrb.TextDocumentView(origin=SUMMARY, name="summary"), row_shares=[3, 2])
    tabs = _estimator_tabs(entities, rrb)
    groups: dict[str, list] = {}
    for e in entities:
        group = e.path.split("/")[0]
        if e.outlier or group in ("force", "error") and tabs:
            continue
        groups.setdefault(group, []).append(
            rrb.TimeSeriesView(name=_VIEW_NAMES.get(e.path, e.path), contents=[f"/{e.path}"]))
    tabs += [rrb.Vertical(*views, name=_TAB_NAMES.get(g, g)) if len(views) <= 3
             else rrb.Grid(*views, name=_TAB_NAMES.get(g, g)) for g, views in groups.items()]
    names = [t.name for t in tabs]
    active = next((names.index(n) for n in _ACTIVE_TAB if n in names), 0)
    layout = rrb.Horizontal(left, rrb.Tabs(*tabs, active_tab=active), column_shares=[2, 3]) if tabs else left
    return rrb.Blueprint(layout, collapse_panels=True)
