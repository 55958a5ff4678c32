"""MJCF generator: the robot as a MuJoCo joint chain, built with ``mujoco.MjSpec``.

Frame: base disc at the origin, z along the undeformed backbone, gravity −z (option); cable j at
angle 2π(j−1)/3 from +x at pitch radius d. Stable names (used by ``twin``):

* bodies ``e1..eN`` (elements), ``disc1..discn`` (disc n = end disc, CoM at its centre);
* joints ``e{i}_axial`` (slide z), ``e{i}_ball`` (relative rotation of element i; its native
  stiffness is the bending one, the numeric ``torsion_stiffness`` holds G·J/le for the twin);
* sites ``disc{m}_c{j}`` (m = 0 base .. n), ``tip`` (end-disc centre);
* numeric ``torsion_stiffness``: G·J/le_i, one value (uniform chain) or N (per element).

An :class:`~models.as_built.AsBuiltRobot` in place of the preset builds that robot: its
robot-wide values, each section from its own length (k elements of s_j/k, every joint
constant and link mass from its element's length), every hole at its own pitch radius,
every disc with its own mass. ``as_drawn(robot)`` gives the preset's model exactly.
* tendons ``cable{j}``: base routing site → every disc → end-disc anchor, length l_j (the
  secondary backbone inside the robot). A weight m_j hanging on an inextensible rope over
  the base routing site moves with −l̇_j: it is the tendon's armature m_j (kinetic energy
  ½·m_j·l̇_j²) plus the constant pull m_j·g of actuator ``weight{j}``;
* actuators ``cable{j}``: pull-only tension source, tendon force gear·ctrl with gear −1 and
  ctrl ∈ [0, max_tension] N; ``weight{j}``: the weight's pull g·(m_j + ctrl), m_j the
  generator's hanging mass (affine bias m_j·g, set by the twin) and ctrl ∈ [0, 10] kg an
  extra mass (a slider in the viewer; the twin leaves it at 0);
* sensors ``tip_pos``, ``tip_quat``: the end-disc pose the twin reads (``data.sensor``);
* default classes ``rod``, ``disc``, ``hole`` (geoms, sites), ``axial``, ``ball`` (joints);
  every geom is contact-free (main class);
* keyframes (``robot_xml`` only): ``home`` (straight, at rest, unloaded) and
  ``load_500g_cable1`` (0.5 kg on cable 1, at rest under this file's own physics).

The tension of cable j at the base is ctrl_j + m_j·(g + l̈_j).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from .as_built import AsBuiltRobot
from .mjcf_layout import MAX_TIMESTEP, ChainLayout, cable_angle, default_elements_per_section
from .mjcf_options import DEFAULTS, check_options
from .params import RobotParams
from .presets import load_robot

__all__ = ["DEFAULTS", "WEIGHT_DROP", "build_spec", "robot_xml", "scene_xml",
           "model_dir", "write_model_files", "MAX_TIMESTEP"]

WEIGHT_DROP = 0.2          # m, where the drawings put an unloaded weight below the base
MODELS_DIR = Path(__file__).resolve().parent

LOAD_KEY = ("load_500g_cable1", 0.5, 1)  # keyframe name, kg, cable
_RGBA = {"rod": [0.75, 0.75, 0.78, 1], "disc": [0.2, 0.45, 0.8, 1],
         "cable": [0.9, 0.5, 0.1, 1], "tip": [1, 0, 0, 1]}


def build_spec(robot: str | RobotParams | AsBuiltRobot, **options) -> mujoco.MjSpec:
    """The robot with its cables and weights (no floor, light or camera) as an ``MjSpec``.

    Args:
        robot: preset name, TOML path, :class:`RobotParams` or :class:`AsBuiltRobot`.
        **options: any of :data:`DEFAULTS` (SI): ``elements_per_section`` k (None: ceil(12/n)),
            ``timestep`` s, ``gravity`` (3,) m/s², ``gravity_on_robot``, ``hanging_masses``
            (3,) kg, ``max_tension`` N, ``damping_time``, ``axial_damping_time``,
            ``armature_time`` s, ``secondary_backbones``, ``disc_mass`` kg (None: the robot's).

    Raises:
        ValueError: unknown option or a value outside its range (the message names it).
    """
    built = robot if isinstance(robot, AsBuiltRobot) else None
    r = built.params if built is not None else load_robot(robot)
    o = check_options(options)
    if o["elements_per_section"] is None:
        o["elements_per_section"] = default_elements_per_section(r.n_sections)
    lay = ChainLayout(r, o["elements_per_section"], o["secondary_backbones"],
                      section_lengths=None if built is None else built.section_lengths)
    n = r.n_sections
    radii = np.full((n + 1, 3), r.pitch_radius) if built is None else built.hole_pitch_radii
    if o["disc_mass"] is not None:
        masses = np.full(n, o["disc_mass"])
    else:
        masses = np.full(n, r.disc_mass) if built is None else built.disc_masses
    spec = mujoco.MjSpec()
    spec.modelname = r.name
    spec.compiler.autolimits = True
    opt = spec.option
    opt.timestep = o["timestep"]
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST   # joint damping implicit
    opt.solver = mujoco.mjtSolver.mjSOL_PGS                    # only cable-friction rows, if any
    opt.gravity = list(o["gravity"])
    opt.disableflags = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.stat.center = [0.0, 0.0, 0.5 * (r.length - WEIGHT_DROP)]
    spec.stat.extent = r.length + WEIGHT_DROP
    cls = _add_defaults(spec, r, lay, o)
    _add_base(spec, r, lay, cls, radii[0])
    _add_chain(spec, r, lay, o, cls, radii, masses)
    _add_cables(spec, r, o)
    _add_sensors(spec)
    # torsion G·J/le: the ball joints' native stiffness is the bending one (twin/elastic.py)
    torsion = [lay.torsion_stiffness] if lay.uniform else lay.element_torsion_stiffness().tolist()
    spec.add_numeric(name="torsion_stiffness", data=torsion)
    return spec


def robot_xml(robot: str | RobotParams | AsBuiltRobot, **options) -> str:
    """MJCF text of :func:`build_spec` with a generated-file header and the keyframes
    ``home`` and ``load_500g_cable1`` (``models/<robot>/robot.xml`` holds the defaults)."""
    built = robot if isinstance(robot, AsBuiltRobot) else None
    r = built.params if built is not None else load_robot(robot)
    spec = build_spec(robot if built is not None else r, **options)
    changed = {k: v for k, v in check_options(options).items() if v != DEFAULTS[k]}
    which = "" if built is None or built.seed is None else f" as built (models.as_built seed {built.seed})"
    spec.comment = (f" Generated by models/mjcf.py (continuum-twin) from the preset {r.name!r}{which}"
                    f"{' with ' + repr(changed) if changed else ' with the generator defaults'}: do not edit."
                    " Regenerate with models.mjcf.write_model_files. NiTi law, cable friction, the"
                    " weights' inertia and the torsion beyond the ball joints' isotropic stiffness live in"
                    " twin/ (Python); see models/README.md. ")
    _add_keyframes(spec)
    return spec.to_xml()


def scene_xml(robot: str | RobotParams) -> str:
    """Menagerie-style scene: includes ``robot.xml``, adds floor, light and a camera."""
    r = load_robot(robot)
    floor = -(WEIGHT_DROP + 0.1)
    # camera "side": from −y and a little above, 1.8·L0 from the mid-robot, so the whole robot and
    # a bend toward ±x (cable 1) fit the 45° field of view; xyaxes = right, up of the image
    target = [0.1 * r.length, 0.0, 0.45 * r.length]
    view = [0.0, -1.0, 0.3]
    norm = math.sqrt(sum(v * v for v in view))
    pos = [t + 1.8 * r.length * v / norm for t, v in zip(target, view)]
    up = [0.0, view[2], -view[1]]  # z_cam = view, x_cam = +x: y_cam = z_cam × x_cam ⊥ view
    up_norm = math.sqrt(up[1] ** 2 + up[2] ** 2)
    cam = " ".join(f"{v:.6g}" for v in pos)
    axes = " ".join(f"{v:.6g}" for v in [1.0, 0.0, 0.0, 0.0, up[1] / up_norm, up[2] / up_norm])
    return f"""<mujoco model="{r.name} scene">
  <include file="robot.xml"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" pos="0 0 {floor:g}" size="0 0 0.05" type="plane" material="groundplane"
      contype="0" conaffinity="0"/>
    <camera name="side" pos="{cam}" xyaxes="{axes}"/>
  </worldbody>
</mujoco>
"""


def model_dir(robot: str | RobotParams) -> Path:
    """``models/<robot name>/``."""
    return MODELS_DIR / load_robot(robot).name


def write_model_files(robot: str | RobotParams, directory: str | Path | None = None) -> tuple[Path, Path]:
    """Write ``robot.xml`` (default options) and ``scene.xml``; returns both paths."""
    out = Path(directory) if directory is not None else model_dir(robot)
    out.mkdir(parents=True, exist_ok=True)
    paths = out / "robot.xml", out / "scene.xml"
    paths[0].write_text(robot_xml(robot), encoding="utf-8")
    paths[1].write_text(scene_xml(robot), encoding="utf-8")
    return paths


# ---- pieces -------------------------------------------------------------------------------
def _add_defaults(spec: mujoco.MjSpec, r: RobotParams, lay: ChainLayout, o: dict) -> dict:
    """Default classes: contact-free geoms (main); ``rod``, ``disc`` geoms, ``hole`` sites;
    ``axial`` (slide E·A/le) and ``ball`` (bending (E·Ip + 3·Es·Is)/le) joints at the mean element
    length le = L0/N (an as-built chain overrides them per element, :func:`_element_joints`)."""
    main = spec.default
    main.geom.contype, main.geom.conaffinity = 0, 0
    cls = {name: spec.add_default(name, main) for name in ("rod", "disc", "hole", "axial", "ball")}
    cyl = mujoco.mjtGeom.mjGEOM_CYLINDER
    g = cls["rod"].geom
    g.type, g.size, g.rgba = cyl, [0.5 * r.backbone_diameter, 0, 0], _RGBA["rod"]
    g = cls["disc"].geom
    g.type, g.size, g.rgba = cyl, [r.disc_radius, 0.5 * r.disc_thickness, 0], _RGBA["disc"]
    cls["hole"].site.size, cls["hole"].site.rgba = [0.6 * r.cable_diameter, 0, 0], _RGBA["cable"]
    ka, kb = lay.axial_stiffness, lay.bending_stiffness
    j = cls["axial"].joint
    j.type, j.axis, j.stiffness = mujoco.mjtJoint.mjJNT_SLIDE, [0, 0, 1], [ka, 0, 0]
    j.damping = [o["axial_damping_time"] * ka, 0, 0]
    # ball: native isotropic stiffness on φ = log(R_rel); the torsion G·J/le added by the twin;
    # damping c = τ_d·k_b, armature τ_a²·k_b on all three rotation DOFs
    j = cls["ball"].joint
    j.type, j.stiffness = mujoco.mjtJoint.mjJNT_BALL, [kb, 0, 0]
    j.damping, j.armature = [o["damping_time"] * kb, 0, 0], o["armature_time"] ** 2 * kb
    return cls


def _disc(body, cls: dict, m: int, radii, *, mass: float | None) -> None:
    kw = {"mass": mass} if mass is not None else {}
    body.add_geom(cls["disc"], name=f"disc{m}", **kw)
    for j in (1, 2, 3):
        a = cable_angle(j)
        d = float(radii[j - 1])                      # this hole's pitch radius, m
        body.add_site(cls["hole"], name=f"disc{m}_c{j}", pos=[d * math.cos(a), d * math.sin(a), 0])


def _rod(body, cls: dict, name: str, length: float, *, mass: float | None) -> None:
    kw = {"mass": mass} if mass is not None else {}
    body.add_geom(cls["rod"], name=name, fromto=[0, 0, 0, 0, 0, length], **kw)


def _add_base(spec: mujoco.MjSpec, r: RobotParams, lay: ChainLayout, cls: dict, radii) -> None:
    _disc(spec.worldbody, cls, 0, radii, mass=None)
    _rod(spec.worldbody, cls, "rod0", 0.5 * float(lay.element_lengths[0]), mass=None)


def _element_joints(lay: ChainLayout, o: dict, cls: dict) -> list[tuple[dict, dict]]:
    """Per element i: (axial, ball) joint attributes beyond the classes, {} where the class holds.

    Axial E·A/le_i, damping τ_ad·k_a; ball (E·Ip + 3·Es·Is)/le_i, damping τ_d·k_b, armature τ_a²·k_b.
    A uniform chain is the classes exactly.
    """
    if lay.uniform:
        return [({}, {})] * lay.n_elements
    ja, jb = cls["axial"].joint, cls["ball"].joint
    ta, td = o["armature_time"], o["damping_time"]
    out = []
    for ka, kb in zip(lay.element_axial_stiffness().tolist(), lay.element_bending_stiffness().tolist()):
        axial = {"stiffness": [ka, 0, 0], "damping": [o["axial_damping_time"] * ka, 0, 0]}
        ball = {"stiffness": [kb, 0, 0], "damping": [td * kb, 0, 0], "armature": ta * ta * kb}
        axial = {} if ka == ja.stiffness[0] else axial
        ball = {} if kb == jb.stiffness[0] else ball
        out.append((axial, ball))
    return out


def _add_chain(spec: mujoco.MjSpec, r: RobotParams, lay: ChainLayout, o: dict, cls: dict, radii, masses) -> None:
    les, n_el = lay.element_lengths.tolist(), lay.n_elements
    gravcomp = 0.0 if o["gravity_on_robot"] else 1.0
    joints = _element_joints(lay, o, cls)
    disc_of = {lay.disc_element(j): j for j in range(1, r.n_sections + 1)}
    parent = spec.worldbody
    for i in range(1, n_el + 1):
        le = les[i - 1]
        # joint i at the mid-point of element i: link i from joint i to i + 1 is (le_i + le_{i+1})/2,
        # the first and last links le_1/2 and le_N/2 (uniform: le, le/2)
        body = parent.add_body(name=f"e{i}", pos=[0, 0, 0.5 * le if i == 1 else 0.5 * (les[i - 2] + le)],
                               gravcomp=gravcomp)
        axial, ball = joints[i - 1]
        body.add_joint(cls["axial"], name=f"e{i}_axial", **axial)
        body.add_joint(cls["ball"], name=f"e{i}_ball", **ball)
        link = 0.5 * le if i == n_el else 0.5 * (le + les[i])
        _rod(body, cls, f"rod{i}", link, mass=lay.line_density * link)
        if i in disc_of:
            j = disc_of[i]
            disc_mass = float(masses[j - 1])
            disc = body.add_body(name=f"disc{j}", pos=[0, 0, 0.5 * le], gravcomp=gravcomp)
            _disc(disc, cls, j, radii[j], mass=disc_mass)
            if disc_mass == 0.0:   # massless: keep the body's (empty) inertial frame at the disc centre
                disc.explicitinertial, disc.mass, disc.ipos, disc.inertia = True, 0.0, [0, 0, 0], [0, 0, 0]
            if j == r.n_sections:
                disc.add_site(name="tip", size=[0.002, 0, 0], rgba=_RGBA["tip"])
        parent = body


def _add_cables(spec: mujoco.MjSpec, r: RobotParams, o: dict) -> None:
    g = math.sqrt(sum(x * x for x in spec.option.gravity))
    for j in (1, 2, 3):
        m = o["hanging_masses"][j - 1]
        # T = ½ m l̇² of the weight on its inextensible rope: tendon armature m
        cable = spec.add_tendon(name=f"cable{j}", width=0.5 * r.cable_diameter, rgba=_RGBA["cable"], armature=m)
        for k in range(r.n_sections + 1):
            cable.wrap_site(f"disc{k}_c{j}")
        # a cable can only pull: tendon force gear·ctrl, gear −1, ctrl ∈ [0, Fmax]
        spec.add_actuator(name=f"cable{j}", target=f"cable{j}", trntype=mujoco.mjtTrn.mjTRN_TENDON,
                          gear=[-1, 0, 0, 0, 0, 0], ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
                          ctrlrange=[0.0, o["max_tension"]])
        # the weight's pull g·(m + ctrl): affine bias m·g, gain g on an extra mass ctrl ∈ [0, 10] kg
        w = spec.add_actuator(name=f"weight{j}", target=f"cable{j}", trntype=mujoco.mjtTrn.mjTRN_TENDON,
                              gear=[-1, 0, 0, 0, 0, 0], ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
                              ctrlrange=[0.0, 10.0])
        w.gaintype, w.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_AFFINE
        w.gainprm[0], w.biasprm[0] = g, m * g


def _add_sensors(spec: mujoco.MjSpec) -> None:
    """The end-disc pose (the twin's readout): ``tip_pos`` (3,) m, ``tip_quat`` (4,) [w, x, y, z]."""
    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name="tip_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=site, objname="tip")
    spec.add_sensor(name="tip_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site, objname="tip")


def _add_keyframes(spec: mujoco.MjSpec, *, settle_s: float = 3.0, damping_scale: float = 200.0) -> None:
    """``home`` (qpos0) and the load keyframe: ``LOAD_KEY`` kg on its cable through the
    ``weight`` actuator's ctrl, settled under this file's physics (MuJoCo alone: linear
    elastic joints, no friction, no NiTi law), with the damping raised ``damping_scale``×
    for ``settle_s`` s of simulated time so it comes to rest (a static equilibrium does
    not depend on damping)."""
    model = spec.compile()
    data = mujoco.MjData(model)
    name, kg, cable = LOAD_KEY
    spec.add_key(name="home", qpos=model.qpos0.tolist(), ctrl=[0.0] * model.nu)
    data.ctrl[model.actuator(f"weight{cable}").id] = kg
    model.dof_damping[:] *= damping_scale
    mujoco.mj_step(model, data, nstep=round(settle_s / model.opt.timestep))
    spec.add_key(name=name, qpos=data.qpos.tolist(), ctrl=data.ctrl.tolist())
