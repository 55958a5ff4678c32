"""The digital twin: the MuJoCo robot, its loads and its lab, behind one small API.

Units SI; base frame = MuJoCo world frame (base disc at the origin, z along the straight
backbone). Model elements are found by name once (``model.joint("e3_ball")``…) and
their addresses kept for the per-step work (the torsion and NiTi torques of the ball
joints, ``twin.elastic``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from models import RobotParams, load_robot
from models.as_built import AsBuiltRobot, resolve
from models.mjcf import build_spec
from models.mjcf_layout import ChainLayout
from models.validation import integer, vector

from .elastic import ball_torques, rotation_vectors, torsion_torques
from .errors import SettleTimeout, SimulationDiverged, diagnose, warning_counts
from .friction import CableSolver
from .material import BendingMaterial
from .niti import NiTiBending, NiTiLaw
from .options import TwinOptions
from .lab_run import TipPush, run_push, sample_schedule
from .readouts import TwinReadouts
from .sensors import Lab, LabRecord
from .step_kernel import LAW_GIVEN, LAW_LINEAR, LAW_NITI, loop_arguments, run_steps

__all__ = ["Twin"]

_CHUNK = 500  # steps between divergence checks (a failure is then replayed step by step)
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class Twin(TwinReadouts):
    """MuJoCo twin of one robot. Build with :meth:`from_robot`.

    Attributes:
        robot: :class:`RobotParams` of the robot as built (``as_built.params``; as drawn: the preset).
        as_built: :class:`AsBuiltRobot`, the robot and lab the twin simulates (the truth).
        options: :class:`TwinOptions`. layout: :class:`ChainLayout`.
        model, data: the MuJoCo model and data (read them; drive the twin through the methods). After a
            step, ``data`` holds what the step left; :meth:`forward` brings its derived quantities to
            the current state.
        steps_taken: physics steps this twin has advanced since it was built (settling included).
        steps_all_twins: class-wide, the steps of every twin built in this process (a benchmark's
            count of a job's MuJoCo work).
    """

    steps_all_twins: int = 0

    def __init__(self, robot: RobotParams, options: TwinOptions,
                 as_built: int | AsBuiltRobot | None = None) -> None:
        self.as_built = resolve(robot, as_built)
        robot = self.as_built.params
        self.robot, self.options = robot, options
        gen = options.generator_options(robot.n_sections)
        self.layout = ChainLayout(robot, gen["elements_per_section"], gen["secondary_backbones"],
                                  section_lengths=self.as_built.section_lengths)
        self.model = build_spec(self.as_built, **gen).compile()
        self.data = mujoco.MjData(self.model)
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)  # keep a blown-up state
        m, n_el = self.model, self.layout.n_elements
        e = range(1, n_el + 1)
        self._ball_q = np.array([m.joint(f"e{i}_ball").qposadr[0] for i in e])      # quaternion (w, x, y, z)
        self._ball_v = np.array([m.joint(f"e{i}_ball").dofadr[0] for i in e])       # ω_x, ω_y, ω_z (element frame)
        self._rot_v = (self._ball_v[:, None] + np.arange(3)).ravel()
        # k_t − k_b: the torsion stiffness beyond the ball joints' native isotropic one
        # per element (N,): G·J/le_i − k_b,i
        ball_ids = np.array([m.joint(f"e{i}_ball").id for i in e])
        self._dk = np.ascontiguousarray(np.broadcast_to(m.numeric("torsion_stiffness").data, (n_el,))
                                        - m.jnt_stiffness[ball_ids])
        self._dk_any = bool(np.any(self._dk != 0.0))
        self._phi = np.zeros((n_el, 3))
        self._axial_q = np.array([m.joint(f"e{i}_axial").qposadr[0] for i in e])
        self._axial_v = np.array([m.joint(f"e{i}_axial").dofadr[0] for i in e])
        self._cable = np.array([m.tendon(f"cable{j}").id for j in (1, 2, 3)])
        self._actuator = np.array([m.actuator(f"cable{j}").id for j in (1, 2, 3)])
        self._weight = np.array([m.actuator(f"weight{j}").id for j in (1, 2, 3)])
        self._route = np.array([[m.site(f"disc{k}_c{j}").id for k in range(robot.n_sections + 1)] for j in (1, 2, 3)])
        self._elements = np.array([m.body(f"e{i}").id for i in e])
        self._discs = np.array([m.body(f"disc{k}").id for k in range(1, robot.n_sections + 1)])
        self._tip_body, self._tip_site = self._discs[-1], m.site("tip").id
        self._tip_sensors = (int(m.sensor("tip_pos").adr[0]), int(m.sensor("tip_quat").adr[0]))
        self._g = float(np.linalg.norm(m.opt.gravity))
        self._material = None
        if options.material == "niti":
            self._material = NiTiBending(NiTiLaw.from_robot(robot), n_elements=n_el,
                                         element_length=self.layout.element_lengths,
                                         radius=0.5 * robot.backbone_diameter)
        elif options.material != "linear":
            self._material = BendingMaterial(
                options.material, n_elements=n_el,
                element_length=self.layout.element_length if self.layout.uniform else self.layout.element_lengths,
                second_moment=robot.backbone_second_moment, youngs_modulus=robot.backbone_youngs_modulus,
                martensite_modulus=robot.backbone_martensite_modulus, hysteresis=options.hysteresis)
        self._mu = robot.friction_coefficient if options.friction else 0.0
        self._cables = CableSolver(m, self._route, self._cable, mu=self._mu,
                                   line_wrap=options.line_wrap if self._mu > 0.0 else 0.0)
        self._gauge_fresh = False   # the solver's gauge is from the latest step at the latest inputs
        # bending law of the compiled loop; the paper's eq 44–46 give their moments from Python
        self._law = (LAW_LINEAR if self._material is None else
                     LAW_NITI if isinstance(self._material, NiTiBending) else LAW_GIVEN)
        ab = self.as_built
        self._lab = Lab(position_noise=options.mocap_position_noise,
                        orientation_noise=options.mocap_orientation_noise, tension_noise=options.tension_noise,
                        gauge_offset=ab.gauge_offset, gauge_gain=ab.gauge_gain, time_skew=ab.time_skew,
                        sample_period=1.0 / options.mocap_rate)
        self._state = np.empty(mujoco.mj_stateSize(m, _STATE))
        self._scratch = mujoco.MjData(m)
        self._view, self._view_key = mujoco.MjData(m), None   # readout copy (TwinReadouts._posed)
        self._kargs = self._kernel_args()
        self.steps_taken = 0
        self._synced = None   # state and inputs of the last readout mj_forward (TwinReadouts._sync)
        self.reset()

    def _kernel_args(self) -> tuple:
        """Arguments of :func:`twin.step_kernel.run_steps` after n: views of the model and data."""
        self._corr = np.zeros((self.layout.n_elements, 2))   # moments on φ⊥, N·m (LAW_GIVEN: set per step)
        section = self._material.kernel_args() if self._law == LAW_NITI else None
        return loop_arguments(self.model, self.data, self._cables, self._ball_q, self._ball_v, self._dk,
                              self._law, section, self._phi, self._corr, self._actuator, self._cable, self._g)

    def _run_compiled(self, n: int) -> None:
        """n steps in :func:`twin.step_kernel.run_steps`; it returns the new time when it integrates itself."""
        t = run_steps(n, *self._kargs, float(self.data.time))
        if self._mu > 0.0:
            self.data.time = t
        self._gauge_fresh = True

    @classmethod
    def from_robot(cls, robot: str | RobotParams, *, as_built: int | AsBuiltRobot | None = None,
                   **options) -> "Twin":
        """Twin of a preset name, TOML path or :class:`RobotParams`; ``options`` as :class:`TwinOptions`.

        ``as_built``: None, the robot as drawn; an int seed >= 0, the robot
        ``models.as_built.as_built(robot, seed)`` (default tolerances); or an :class:`AsBuiltRobot`.
        """
        r = load_robot(robot)
        return cls(r, TwinOptions.from_kwargs(**options), as_built)

    # ---- state and inputs -----------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    def reset(self, seed: int | None = None) -> None:
        """Straight robot at rest, t = 0, the options' hanging masses, no tension, no wrench.

        ``seed`` (int >= 0) reseeds the noise generator (default: ``options.seed``).
        """
        if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
            raise ValueError(f"seed = {seed!r} is out of range: allowed an integer >= 0")
        mujoco.mj_resetData(self.model, self.data)
        self.rng = np.random.default_rng(self.options.seed if seed is None else int(seed))
        self._disc_wrench = np.zeros((self.robot.n_sections, 6))
        self._next_sample = 0
        self._lab.reset()
        if self._material is not None:
            self._material.reset()
        self._cables.reset()
        self.set_hanging_masses(self.options.hanging_masses)

    def set_tensions(self, tensions) -> None:
        """Actuator pull (3,) N on cables 1..3 at their free ends, each in [0, max_tension].

        It adds to the hanging weights' pull: at rest cable j carries tensions[j] + m_j·g.
        """
        t = vector("tensions", tensions, 3, 0.0, self.options.max_tension)
        self.data.ctrl[self._actuator] = t
        self._gauge_fresh, self._synced = False, None

    def set_hanging_masses(self, masses) -> None:
        """Masses (3,) kg in [0, 10] hung on cables 1..3: inertia m (tendon armature), pull m·g."""
        mass = vector("hanging_masses", masses, 3, 0.0, 10.0)
        self.model.tendon_armature[self._cable] = mass
        self.model.actuator_biasprm[self._weight, 0] = mass * self._g
        mujoco.mj_setConst(self.model, self._scratch)   # on scratch data: it resets qpos
        self._synced = None
        self.data.qfrc_applied[:] = 0.0                 # cable forces are re-solved every step
        self._gauge_fresh = False
        mujoco.mj_forward(self.model, self.data)

    @property
    def hanging_masses(self) -> np.ndarray:
        """(3,) kg."""
        return self.model.tendon_armature[self._cable].copy()

    def set_tip_wrench(self, wrench) -> None:
        """External wrench (6,) [force N, moment N·m] at the end-disc centre, base frame (|·| ≤ 1e3)."""
        self._put_wrench(self.robot.n_sections, wrench)

    def set_disc_wrench(self, disc: int, wrench) -> None:
        """External wrench (6,) [force N, moment N·m] at the centre of disc 1..n (n: end disc), base frame.

        Each disc keeps its own wrench until set again or :meth:`reset`; ``truth().wrench`` is the end disc's.
        """
        self._put_wrench(integer("disc", disc, 1, self.robot.n_sections), wrench)

    def _put_wrench(self, k: int, wrench) -> None:
        """:meth:`set_disc_wrench` for a checked disc k; a float64 (6,) array within ±1e3 (NaN is not)
        is taken without the per-entry check."""
        if (type(wrench) is np.ndarray and wrench.shape == (6,) and wrench.dtype == np.float64
                and np.abs(wrench).max() <= 1e3):
            w = wrench
        else:
            w = vector("wrench", wrench, 6, -1e3, 1e3)
        self._disc_wrench[k - 1] = w
        self.data.xfrc_applied[self._discs[k - 1]] = w   # a disc body's CoM (inertial frame) is its centre
        self._synced = None

    @property
    def disc_wrenches(self) -> np.ndarray:
        """(n, 6) [N, N·m], base frame: the wrench on discs 1..n."""
        return self._disc_wrench.copy()

    # ---- time stepping --------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance n >= 1 steps. Raises :class:`SimulationDiverged` on a MuJoCo warning or NaN."""
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
            raise ValueError(f"n = {n!r} is out of range: allowed an integer >= 1")
        self._step(int(n))

    def _step(self, n: int) -> None:
        """:meth:`step` for a checked int n >= 1."""
        done = 0
        while done < n:
            chunk = min(int(n) - done, _CHUNK)
            self._advance(chunk)
            done += chunk
            self._count_steps(chunk)

    def _count_steps(self, n: int) -> None:
        self.steps_taken += n
        Twin.steps_all_twins += n

    def _advance(self, n: int) -> None:
        m, d = self.model, self.data
        before, saved = int(d.warning.number.sum()), self._checkpoint()   # warning counts only grow
        self._synced = None
        if self._law == LAW_GIVEN:
            for _ in range(n):
                self._one_step()
        elif self._material is not None or self._mu > 0.0 or self._dk_any or np.any(
                m.tendon_armature[self._cable] > 0.0):
            self._run_compiled(n)
        else:
            mujoco.mj_step(m, d, nstep=n)
        if int(d.warning.number.sum()) == before and np.isfinite(d.qvel).all():
            return
        self._restore(saved)   # replay to find the failing step (deterministic)
        for _ in range(n):
            t, before = self.time, warning_counts(d)
            self._one_step()
            bad = diagnose(m, d, before)
            if bad is not None:
                raise SimulationDiverged(t, bad[1], bad[0])
        raise SimulationDiverged(saved[0], "", "divergence not reproduced on replay")

    def _checkpoint(self) -> tuple:
        mujoco.mj_getState(self.model, self.data, self._state, _STATE)
        mat = None if self._material is None else self._material.get_state()
        d = self.data
        return (self.time, self._state.copy(), mat, d.site_xpos.copy(), d.ten_length.copy(), d.ten_velocity.copy(),
                self._cables.get_state(), self._gauge_fresh)

    def _restore(self, saved: tuple) -> None:
        d = self.data
        self._synced = None
        mujoco.mj_setState(self.model, d, saved[1], _STATE)
        if self._material is not None:
            self._material.set_state(saved[2])
        d.site_xpos[:], d.ten_length[:], d.ten_velocity[:] = saved[3], saved[4], saved[5]
        self._cables.set_state(saved[6])
        self._gauge_fresh = saved[7]

    def _elastic_torques(self) -> None:
        """Ball-joint torques MuJoCo does not apply (twin/elastic.py) into ``qfrc_applied``.

        Torsion (k_t − k_b) and, with a bending law, its correction on θ = φ⊥, mapped by J_l⁻¹(φ).
        The Python form of the compiled loop's torque (a test reference; the loop computes its own).
        """
        d = self.data
        if self._material is None:
            torsion_torques(d.qpos, self._ball_q, self._dk, self._ball_v, d.qfrc_applied)
            return
        rotation_vectors(d.qpos, self._ball_q, self._phi)
        # NiTi fibre law or eq 44–46 per joint (+ hysteresis) on the bending part φ⊥ of the relative rotation
        ball_torques(self._phi, self._material.correction(self._phi[:, :2]), self._dk, self._ball_v,
                     d.qfrc_applied)

    def _one_step(self) -> None:
        """One step of the compiled loop; the paper's laws (eq 44–46) hand it their moments on φ⊥."""
        if self._law == LAW_GIVEN:
            rotation_vectors(self.data.qpos, self._ball_q, self._phi)
            self._corr[:] = self._material.correction(self._phi[:, :2])
        self._run_compiled(1)

    def run(self, duration: float, *, callback=None) -> LabRecord:
        """Simulate ``duration`` s, sampling the lab at the mocap rate (samples at k/rate s).

        ``callback(twin, measurement)``, if given, runs after every sample (it may change
        tensions, weights or the wrench). Returns the measurements, in time order, as a
        :class:`LabRecord` (fixed-size buffers sized for the run; a sequence of LabSample).
        """
        count, end, due_step = sample_schedule(self, duration)
        h = self.model.opt.timestep
        record = LabRecord(count)
        for _ in range(count):
            due, now = due_step(self._next_sample), round(self.time / h)
            if due > now:
                self._step(due - now)
            sample = self.measure()
            record.append(sample)
            self._next_sample += 1
            if callback is not None:
                callback(self, sample)
        now = round(self.time / h)
        if end > now:
            self._step(end - now)
        return record

    def run_push(self, duration: float, push: TipPush, *, block_end=None, on_block=None) -> LabRecord:
        """:meth:`run` with the tip wrench of ``push`` (:class:`twin.lab_run.TipPush`) set after every
        sample, in compiled blocks of samples (twin/lab_kernel.py): the numbers of that per-sample loop.

        ``block_end()`` -> (τ s, slack s): a block ends after the first sample whose time − push.origin +
        slack ≥ τ (asked before each block; None: blocks end only with the noise draws).
        ``on_block(twin, record, start, stop)`` runs after each block with its rows filled and the twin
        at its last sample (the push for the next interval already set; the record's derived columns, true_q and
        the measured tip_rotation, are computed at its next read, ``record.true_q`` or ``record[i]``:
        its raw ``_buf`` holds them only after one); it must not change the twin's
        inputs or draw from ``twin.rng``. Twins that the compiled loop does not step (the paper's eq 44–46
        laws, no compiled term at all), and a run whose first sample is due before any step while the
        gauge is not the last step's (an input changed since), run the per-sample loop.
        """
        return run_push(self, duration, push, block_end=block_end, on_block=on_block)

    def settle(self, *, tol: float = 1e-7, max_time: float = 20.0, damping_time: float = 0.05) -> float:
        """Run until at rest: returns the simulated time it took, s.

        Rotation damping is raised to ``damping_time``·bending stiffness meanwhile (damping
        does not move an equilibrium); at rest every backbone point and hanging weight moves
        slower than ``tol`` m/s. :class:`SettleTimeout` (a RuntimeError) if that takes longer than
        ``max_time`` s.
        """
        m = self.model
        for name, v, lo, hi in (("tol", tol, 1e-15, 1.0), ("max_time", max_time, 0.0, 1e4),
                                ("damping_time", damping_time, 0.0, 10.0)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                raise ValueError(f"{name} = {v!r} is out of range: allowed [{lo}, {hi}]")
        start, saved = self.time, m.dof_damping[self._rot_v].copy()
        m.dof_damping[self._rot_v] = damping_time * m.jnt_stiffness[m.dof_jntid[self._rot_v]]
        try:
            while True:
                self.step(max(1, round(0.02 / m.opt.timestep)))
                if self._speed() < tol:
                    return self.time - start
                if self.time - start > max_time:
                    raise SettleTimeout(self.time, max_time, self._speed())
        finally:
            m.dof_damping[self._rot_v] = saved
            self._synced = None

    def _speed(self) -> float:
        d = self.data
        hinge = np.max(np.abs(d.qvel[self._rot_v])) * self.robot.length
        axial = np.max(np.abs(d.qvel[self._axial_v]))
        return float(max(hinge, axial))
