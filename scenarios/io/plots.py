"""Figures of a run directory: the paper's Fig 2 and Fig 4–6, the step response, the error budget.

Reads what a scenario wrote (``summary.json`` and its CSV series and tables; columns as
spelled by ``scenarios.io.names``) and writes PNG and SVG next to them (or into ``out``).
Needs matplotlib (the ``[plot]`` extra); the rest of the project does not.

    x-push, push, estimate  fig4-6_force      true vs estimated Fx, Fz per observer, and |ΔF|
    hanging-weights         fig2_beta_vs_weight  β vs weight: twin, models, paper formula
    step-response           step_response     β after the step, the identified G(s) fit, the model
    error-budget            error_budget      each source's contribution to the |ΔF| MAE
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from scenarios.io import names
from scenarios.io.results import SUMMARY_FILE

__all__ = ["RunData", "plot_run", "FIGURES", "FORMATS"]

FORMATS = ("png", "svg")
_AXES = ("x", "y", "z")
_ESTIMATOR_COLORS = {"IFS": "tab:blue", "EIFS": "tab:green", "EFOGM": "tab:orange"}
_MODE_STYLES = {"constant": "-", "model": "--", "oracle": ":", "measured": "-."}


def _style(label: str) -> dict:
    """Colour by estimator, line style by Lc mode (``EIFS/constant``)."""
    est, _, mode = label.partition("/")
    return {"color": _ESTIMATOR_COLORS.get(est), "ls": _MODE_STYLES.get(mode, "-")}


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise ValueError("plotting needs matplotlib: pip install 'continuum-twin[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


class RunData:
    """One run directory: ``summary`` (dict), ``series(file) -> {column: (N,) array}``, ``table(name)``."""

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir)
        path = self.dir / SUMMARY_FILE
        if not path.is_file():
            raise ValueError(f"run directory {str(self.dir)!r} has no {SUMMARY_FILE} (is it a finished run?)")
        try:
            self.summary = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: cannot be read: {exc}") from None
        self.scenario = self.summary.get("scenario", "")

    def _rows(self, name: str) -> tuple[list[str], list[list[str]]]:
        path = self.dir / name
        if not path.is_file():
            raise ValueError(f"run directory {str(self.dir)!r} lacks {name}")
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            raise ValueError(f"{path} is empty")
        return rows[0], rows[1:]

    def series(self, name: str) -> dict[str, np.ndarray]:
        """{column: (N,) float array} of the series CSV ``name`` (e.g. "force.csv")."""
        header, rows = self._rows(name)
        data = np.array(rows, dtype=float).reshape(len(rows), len(header))
        return {h: data[:, i] for i, h in enumerate(header)}

    def table(self, name: str) -> tuple[list[str], list[list[str]]]:
        return self._rows(f"table_{name}.csv")


def _save(plt, fig, out: Path, stem: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in FORMATS:
        p = out / f"{stem}.{fmt}"
        fig.savefig(p, dpi=110, bbox_inches="tight")
        paths.append(p)
    plt.close(fig)
    return paths


def _head(key: str) -> str:
    return names.column(key)


def _push(run: RunData, out: Path) -> list[Path]:
    """Fig 4–6: true vs estimated force per estimator (x and z), and |ΔF| (physical Lc modes)."""
    plt = _pyplot()
    force = run.series("force.csv")
    t = force[names.TIME_COLUMN]
    cols = {ax: names.sources(force, _head(names.force(ax, ""))) for ax in _AXES}
    labels = [lab for lab in cols["x"] if lab != "true"]
    shown = [lab for lab in labels if not lab.endswith("/measured")]   # mocap Lc: ~10² N of noise
    has_truth = "true" in cols["x"]
    fig, ax = plt.subplots(3 if has_truth else 2, 1, figsize=(9, 9 if has_truth else 6.5), sharex=True)
    for a, axis in zip(ax[:2], ("x", "z")):
        if has_truth:
            a.plot(t, force[cols[axis]["true"]], "k", lw=2.5, label="true")
        for lab in shown:
            a.plot(t, force[cols[axis][lab]], lw=1, label=lab, **_style(lab))
        a.set_ylabel(f"F{axis} (N)")
    if has_truth:
        for lab in shown:
            err = np.linalg.norm([force[cols[x][lab]] - force[cols[x]["true"]] for x in _AXES], axis=0)
            ax[2].plot(t, err, lw=1, label=lab, **_style(lab))
        ax[2].set_ylabel("|ΔF| (N)")
    ax[-1].set_xlabel("time (s)")
    ax[0].legend(ncol=3, fontsize=7)
    where = run.summary.get("direction", run.summary.get("log", ""))
    ax[0].set_title(f"{run.scenario}: {run.summary.get('robot', '')}, {where} (mocap-Lc estimates omitted)")
    return _save(plt, fig, out, "fig4-6_force")


def _hanging(run: RunData, out: Path) -> list[Path]:
    """Fig 2: β against the weight: twin (mocap, true), the models and the paper's formula."""
    plt = _pyplot()
    header, rows = run.table("beta_vs_weight")
    col = {h: i for i, h in enumerate(header)}

    def values(h):
        return np.array([float(r[col[h]]) for r in rows])

    w = values("weight_g")
    fig, ax = plt.subplots(figsize=(7, 5))
    for h, style, label in (("beta_measured_rad", "o", "twin, mocap"), ("beta_true_rad", "x", "twin, true")):
        ax.plot(w, values(h), style, label=label)
    for h in header:
        if h.startswith("beta_model_"):
            ax.plot(w, values(h), "-", label=h.removeprefix("beta_").removesuffix("_rad"))
    if "beta_formula_rad" in col and rows and rows[0][col["beta_formula_rad"]] not in ("", "None"):
        ax.plot(w, values("beta_formula_rad"), "--", label="paper eq 42/43")
    lim = run.summary.get("validity_beta_rad")
    if lim is not None and lim < 1.2 * np.max(values("beta_measured_rad")):
        ax.axhline(lim, color="grey", lw=0.8, ls=":", label="β = 0.2n (eq 6)")
    ax.set_xlabel("weight (g)")
    ax.set_ylabel("β (rad)")
    ax.set_title(f"hanging weights (Fig 2): {run.summary.get('robot', '')}, cable {run.summary.get('cable', '')}")
    ax.legend(fontsize=8)
    return _save(plt, fig, out, "fig2_beta_vs_weight")


def _step(run: RunData, out: Path) -> list[Path]:
    """β after the step: twin and the second-order fit; the analytic model."""
    plt = _pyplot()
    q = run.series("q.csv")
    beta = names.sources(q, _head(names.q("beta", "")))
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(q[names.TIME_COLUMN], q[beta["measured"]], ".", ms=2, label="twin, mocap")
    for src in ("fit_measured", "true"):
        if src in beta:
            ax.plot(q[names.TIME_COLUMN], q[beta[src]], lw=1.2, label=src)
    if (run.dir / f"{names.MODEL_GROUP}.csv").is_file():
        model = run.series(f"{names.MODEL_GROUP}.csv")
        for src, c in names.sources(model, _head(names.model_q("beta", ""))).items():
            ax.plot(model[names.TIME_COLUMN], model[c], "--", lw=1, label=f"model {src}")
    ident = run.summary.get("identified", {}).get("twin_measured", {})
    ax.set_title(f"step response: {run.summary.get('robot', '')}, identified ωn = "
                 f"{ident.get('omega_n_rad_s', float('nan')):.2f} rad/s, ζ = {ident.get('zeta', float('nan')):.4f}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("β (rad)")
    ax.legend(fontsize=8)
    return _save(plt, fig, out, "step_response")


def _budget(run: RunData, out: Path) -> list[Path]:
    """Each source's contribution to the |ΔF| MAE, per estimator (mean over seeds)."""
    plt = _pyplot()
    contrib = run.summary["contribution_N"]
    sources = list(contrib)
    estimators = sorted({e for s in contrib.values() for e in s})
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(sources) * max(len(estimators), 1) / 2 + 1.5))
    h = 0.8 / max(len(estimators), 1)
    y = np.arange(len(sources))
    for i, e in enumerate(estimators):
        vals = [contrib[s].get(e, {}).get("mean", np.nan) if isinstance(contrib[s].get(e), dict)
                else contrib[s].get(e, np.nan) for s in sources]
        ax.barh(y + i * h, vals, height=h, label=e)
    ax.set_yticks(y + 0.4 - h / 2, sources)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("contribution to |ΔF| MAE (N)")
    ax.set_title(f"error budget: {run.summary.get('robot', '')}")
    ax.legend()
    return _save(plt, fig, out, "error_budget")


FIGURES = {"x-push": _push, "push": _push, "estimate": _push, "hanging-weights": _hanging,
           "step-response": _step, "error-budget": _budget}


def plot_run(run_dir: str | Path, out: str | Path | None = None) -> list[Path]:
    """Write the figures of one run (or of every run in its sub-directories); returns the paths."""
    root = Path(run_dir)
    dirs = [root] if (root / SUMMARY_FILE).is_file() else sorted(p.parent for p in root.glob(f"*/{SUMMARY_FILE}"))
    if not dirs:
        raise ValueError(f"{str(root)!r} holds no run (no {SUMMARY_FILE} in it or its sub-directories)")
    paths = []
    for d in dirs:
        run = RunData(d)
        if run.scenario not in FIGURES:
            raise ValueError(f"{d}: no figures for scenario {run.scenario!r}; known: {sorted(FIGURES)}")
        target = d if out is None else Path(out) / (d.name if d != root else "")
        paths += FIGURES[run.scenario](run, target)
    return paths
