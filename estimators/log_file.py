"""Lab logs on disk: the CSV / Parquet schema of a mocap + tension-gauge recording.

One row per sample, one column per scalar, SI units in every column name:

=====================================  =====================================================
column                                 meaning
=====================================  =====================================================
``time_s``                             sample time, s, strictly increasing
``tip_x_m``, ``tip_y_m``, ``tip_z_m``  mocap end-disc centre, m, robot base frame
orientation, either of                 the end-disc orientation in the base frame:
``R11`` … ``R33`` (9 columns)          rotation matrix R, row-major; column j of R is disc
                                       axis j (x, y, z = disc normal) in base coordinates,
                                       so ``R_ij`` = base component i of disc axis j
``qw``, ``qx``, ``qy``, ``qz``         the same rotation as a unit quaternion, **scalar
                                       first** (Hamilton): R = R(q) maps disc-frame vectors
                                       to the base frame; sign of q free
``tension_1_N`` … ``tension_3_N``      tension-gauge readings of cables 1..3, N
optional ``ref_Fx_N`` … ``ref_Fz_N``,  reference wrench on the end-disc centre (e.g. a
``ref_Mx_Nm`` … ``ref_Mz_Nm``          force/torque sensor), base frame; forces alone allowed
optional ``true_beta_rad``,            the true configuration q (simulation only: the
``true_gamma_rad``, ``true_Lc_m``      ``oracle`` Lc mode)
=====================================  =====================================================

Other columns are ignored. If both orientation forms are given, the matrix is used.
CSV: a header row then numbers (``repr`` of a float round-trips exactly). Parquet: the
same column names, float64 (read with pyarrow, imported only for Parquet). numpy only
otherwise.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .measurement import MeasurementLog

__all__ = ["TIME", "POSITION", "ROTATION", "QUATERNION", "TENSIONS", "REFERENCE_FORCE",
           "REFERENCE_MOMENT", "TRUE_Q", "load_log", "save_log", "log_columns", "quaternion_to_matrix"]

TIME = "time_s"
POSITION = ("tip_x_m", "tip_y_m", "tip_z_m")
ROTATION = tuple(f"R{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
QUATERNION = ("qw", "qx", "qy", "qz")
TENSIONS = ("tension_1_N", "tension_2_N", "tension_3_N")
REFERENCE_FORCE = ("ref_Fx_N", "ref_Fy_N", "ref_Fz_N")
REFERENCE_MOMENT = ("ref_Mx_Nm", "ref_My_Nm", "ref_Mz_Nm")
TRUE_Q = ("true_beta_rad", "true_gamma_rad", "true_Lc_m")

_MAX_TIP_DISTANCE_M = 2.0   # a continuum robot's end disc beyond 2 m of its base: not metres
_MAX_TENSION_N = 1e4
_MAX_SAMPLE_INTERVAL_S = 1.0  # mocap runs at tens to hundreds of Hz: 1 s steps are milliseconds
_ORTHO_TOL = 1e-3           # |RᵀR − I|, | |q| − 1 |


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions [w, x, y, z] (scalar first) -> (N, 3, 3) rotation matrices."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"log file {str(path)!r} cannot be read: {exc}") from None
    if len(rows) < 2:
        raise ValueError(f"log file {str(path)!r}: need a header row and at least one sample")
    header = [h.strip() for h in rows[0]]
    cols: dict[str, list] = {h: [] for h in header}
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"log file {str(path)!r} line {i}: {len(row)} cells, the header has {len(header)}")
        for h, cell in zip(header, row):
            cols[h].append(cell.strip())
    out = {}
    for h, cells in cols.items():
        try:
            out[h] = np.array([float(c) if c else np.nan for c in cells])
        except ValueError:
            if h in _KNOWN:
                bad = next(c for c in cells if not _is_float(c))
                raise ValueError(f"log file {str(path)!r}: column {h!r} holds {bad!r}, not a number") from None
    return out


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return bool(not text)
    return True


def _read_parquet(path: Path) -> dict[str, np.ndarray]:
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise ValueError("reading Parquet needs pyarrow (pip install pyarrow)") from None
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"log file {str(path)!r} cannot be read as Parquet: {exc}") from None
    out = {}
    for name in table.column_names:
        try:
            out[name] = np.asarray(table.column(name).to_numpy(), dtype=float)
        except (TypeError, ValueError):
            if name in _KNOWN:
                raise ValueError(f"log file {str(path)!r}: column {name!r} is not numeric") from None
    return out


_KNOWN = {TIME, *POSITION, *ROTATION, *QUATERNION, *TENSIONS, *REFERENCE_FORCE, *REFERENCE_MOMENT, *TRUE_Q}


def _block(cols: dict, names: tuple[str, ...], where: str, *, required: bool) -> np.ndarray | None:
    present = [n for n in names if n in cols]
    if not present and not required:
        return None
    missing = [n for n in names if n not in cols]
    if missing:
        raise ValueError(f"{where}: missing column(s) {missing} (have {sorted(cols)})")
    data = np.column_stack([cols[n] for n in names])
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{where}: column {names[c]!r} row {r + 1} is {float(data[r, c])!r} "
                         f"(NaN / empty / inf are not allowed; {int(bad.sum())} such cells)")
    return data


def _columns_to_log(cols: dict, where: str) -> MeasurementLog:
    time = _block(cols, (TIME,), where, required=True)[:, 0]
    steps = np.diff(time)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise ValueError(f"{where}: column {TIME!r} must be strictly increasing; row {i + 2} "
                         f"({float(time[i + 1])!r} s) follows {float(time[i])!r} s")
    if steps.size and float(np.median(steps)) > _MAX_SAMPLE_INTERVAL_S:
        raise ValueError(f"{where}: median sample interval {float(np.median(steps)):g} of {TIME!r}; the schema "
                         f"wants seconds (milliseconds? divide by 1000)")
    position = _block(cols, POSITION, where, required=True)
    far = float(np.max(np.linalg.norm(position, axis=1)))
    if far > _MAX_TIP_DISTANCE_M:
        raise ValueError(f"{where}: tip position up to {far:g} from the base; the schema wants metres "
                         f"(millimetres? divide by 1000)")
    if all(n in cols for n in ROTATION) or not any(n in cols for n in QUATERNION):
        rotation = _block(cols, ROTATION, where, required=True).reshape(-1, 3, 3)
        err = float(np.max(np.abs(np.einsum("nki,nkj->nij", rotation, rotation) - np.eye(3))))
        if err > _ORTHO_TOL:
            raise ValueError(f"{where}: R11..R33 is not a rotation matrix (|RᵀR − I| up to {err:.3g})")
        if np.any(np.linalg.det(rotation) < 0):
            raise ValueError(f"{where}: R11..R33 has det < 0 (a reflection, not a rotation)")
    else:
        quat = _block(cols, QUATERNION, where, required=True)
        err = float(np.max(np.abs(np.linalg.norm(quat, axis=1) - 1.0)))
        if err > _ORTHO_TOL:
            raise ValueError(f"{where}: qw, qx, qy, qz is not a unit quaternion (| |q| − 1 | up to {err:.3g})")
        rotation = quaternion_to_matrix(quat / np.linalg.norm(quat, axis=1, keepdims=True))
    tensions = _block(cols, TENSIONS, where, required=True)
    if np.max(np.abs(tensions)) > _MAX_TENSION_N:
        raise ValueError(f"{where}: tensions up to {np.max(np.abs(tensions)):g}; the schema wants N "
                         f"(at most {_MAX_TENSION_N:g})")
    force = _block(cols, REFERENCE_FORCE, where, required=False)
    moment = _block(cols, REFERENCE_MOMENT, where, required=False)
    if moment is not None and force is None:
        raise ValueError(f"{where}: reference moments without reference forces {list(REFERENCE_FORCE)}")
    wrench = None if force is None else np.hstack([force, np.zeros_like(force) if moment is None else moment])
    return MeasurementLog(time=time, tip_position=position, tip_rotation=rotation, tensions=tensions,
                          true_wrench=wrench, true_q=_block(cols, TRUE_Q, where, required=False))


def load_log(path: str | Path, *, tension_correction=None) -> MeasurementLog:
    """A lab log file (``.csv`` or ``.parquet``, schema in this module's docstring) as a
    :class:`MeasurementLog`; ValueError naming the file, column and row (data rows counted
    from 1 after the header) of bad input.

    Args:
        tension_correction: optional callable (N, 3) gauge readings N -> (N, 3) tensions N,
            e.g. ``Calibration.gauges.correct``.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"log file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise ValueError(f"log file {str(path)!r}: suffix {suffix!r} is not one of ['.csv', '.parquet']")
    cols = _read_parquet(path) if suffix == ".parquet" else _read_csv(path)
    log = _columns_to_log(cols, f"log file {str(path)!r}")
    if tension_correction is not None:
        log = MeasurementLog(time=log.time, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                             tensions=tension_correction(log.tensions), true_wrench=log.true_wrench,
                             true_q=log.true_q)
    return log


def log_columns(log: MeasurementLog) -> dict[str, np.ndarray]:
    """{column: (N,) array} of ``log`` in the schema (rotation as R11..R33, exact)."""
    cols = {TIME: log.time}
    cols.update({n: log.tip_position[:, k] for k, n in enumerate(POSITION)})
    flat = log.tip_rotation.reshape(-1, 9)
    cols.update({n: flat[:, k] for k, n in enumerate(ROTATION)})
    cols.update({n: log.tensions[:, k] for k, n in enumerate(TENSIONS)})
    if log.true_wrench is not None:
        cols.update({n: log.true_wrench[:, k] for k, n in enumerate(REFERENCE_FORCE + REFERENCE_MOMENT)})
    if log.true_q is not None:
        cols.update({n: log.true_q[:, k] for k, n in enumerate(TRUE_Q)})
    return cols


def save_log(log: MeasurementLog, path: str | Path, *, truth_q: bool = True) -> Path:
    """Write ``log`` (raw sensors, reference wrench and, if ``truth_q``, the true q) in the
    schema; ``.csv`` (float ``repr``: exact) or ``.parquet`` (float64: exact)."""
    path = Path(path)
    cols = log_columns(log)
    if not truth_q:
        cols = {k: v for k, v in cols.items() if k not in TRUE_Q}
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ValueError("writing Parquet needs pyarrow (pip install pyarrow)") from None
        pq.write_table(pa.table(cols), path)
        return path
    if suffix != ".csv":
        raise ValueError(f"log file {str(path)!r}: suffix {suffix!r} is not one of ['.csv', '.parquet']")
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(names)
        w.writerows([repr(float(v)) for v in row] for row in data)
    return path
