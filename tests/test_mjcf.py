"""MJCF generator: committed files, scenes, chain geometry and joint constants against closed forms."""

import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from models import load_robot
from models.mjcf import build_spec, model_dir, robot_xml, scene_xml
from models.mjcf_layout import ChainLayout, default_elements_per_section

PRESETS = ["paper-3disc", "paper-7disc"]
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("robot", PRESETS)
def test_committed_xml_is_generator_output(robot):
    d = model_dir(robot)
    assert (d / "robot.xml").read_text(encoding="utf-8") == robot_xml(robot)
    assert (d / "scene.xml").read_text(encoding="utf-8") == scene_xml(robot)


@pytest.mark.parametrize("robot", PRESETS)
def test_scene_steps_one_second_without_warning(robot):
    model = mujoco.MjModel.from_xml_path(str(model_dir(robot) / "scene.xml"))
    data = mujoco.MjData(model)
    data.ctrl[model.actuator("cable1").id] = 5.0   # load it, so something happens
    mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))
    z = data.site("tip").xmat.reshape(3, 3)[:, 2]
    assert z[0] > 0.01   # cable 1 (at +x) bent the robot toward +x


def test_models_package_imports_without_mujoco():
    code = ("import sys; sys.modules['mujoco'] = None; import models; "
            "from models.mjcf_layout import ChainLayout; print(models.load_robot('paper-7disc').n_discs)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "7"


@pytest.mark.parametrize("robot, k", [("paper-7disc", 1), ("paper-7disc", 2), ("paper-3disc", 6)])
def test_constant_curvature_joint_angles_put_tip_on_the_arc(robot, k):
    """Bending every ball joint by κ·le about y: tip tangent exact, tip position off the arc by O(1/N²)."""
    r = load_robot(robot)
    model = build_spec(robot, elements_per_section=k).compile()
    data = mujoco.MjData(model)
    lay = ChainLayout(r, k)
    beta = 0.8
    for i in range(1, lay.n_elements + 1):
        half = 0.5 * beta / lay.n_elements                 # rotation about y bends toward +x
        data.joint(f"e{i}_ball").qpos[:] = [math.cos(half), 0.0, math.sin(half), 0.0]
    mujoco.mj_kinematics(model, data)
    arc = r.length / beta * np.array([1 - math.cos(beta), 0.0, math.sin(beta)])   # eq 1, γ = 0
    tip, rot = data.site("tip").xpos, data.site("tip").xmat.reshape(3, 3)
    assert rot[:, 2] == pytest.approx([math.sin(beta), 0.0, math.cos(beta)], abs=1e-12)
    err = np.linalg.norm(tip - arc) / r.length
    # midpoint chain, θ = β/N: z_tip = le/2 + le·Σ_{i<N} cos iθ + le/2·cos Nθ
    #   = L0 (1 − β²/6 − β²/(12 N²)) + O(β⁴): second order in 1/N, coefficient 1/12
    expected = beta**2 / (12 * lay.n_elements**2)
    assert err == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize("robot", PRESETS)
def test_joint_constants_are_the_beam_values(robot):
    r = load_robot(robot)
    model = build_spec(robot).compile()
    k = default_elements_per_section(r.n_sections)
    le = r.length / (r.n_sections * k)
    ei = r.backbone_youngs_modulus * r.backbone_second_moment + 3 * r.cable_youngs_modulus * r.cable_second_moment
    gj = r.backbone_youngs_modulus / (2 * (1 + r.backbone_poisson_ratio)) * math.pi * r.backbone_diameter**4 / 32
    ea = r.backbone_youngs_modulus * math.pi * r.backbone_diameter**2 / 4
    assert model.joint("e1_ball").stiffness[0] == pytest.approx(ei / le, rel=1e-12)
    assert model.numeric("torsion_stiffness").data[0] == pytest.approx(gj / le, rel=1e-12)
    assert model.joint("e2_axial").stiffness[0] == pytest.approx(ea / le, rel=1e-12)
    # series of N springs = the whole rod: L0/(EA) and L0/(EI)
    n = r.n_sections * k
    assert n / model.joint("e1_axial").stiffness[0] == pytest.approx(r.length / ea, rel=1e-12)
    # robot mass: backbone + 3 secondary backbones + n discs (the base half-link is fixed)
    moving = sum(model.body(f"e{i}").mass[0] for i in range(1, n + 1)) + r.n_sections * r.disc_mass
    lin = r.backbone_density * r.backbone_area + 3 * r.cable_density * r.cable_area
    assert moving == pytest.approx(lin * (r.length - le / 2) + r.n_sections * r.disc_mass, rel=1e-9)


@pytest.mark.parametrize("robot", PRESETS)
def test_cable_routing_sites(robot):
    r = load_robot(robot)
    model = build_spec(robot).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for j in (1, 2, 3):
        a = 2 * math.pi * (j - 1) / 3
        for m in range(r.n_sections + 1):
            p = data.site(f"disc{m}_c{j}").xpos
            assert p == pytest.approx([r.pitch_radius * math.cos(a), r.pitch_radius * math.sin(a),
                                       m * r.length / r.n_sections], abs=1e-12)
    mujoco.mj_tendon(model, data)
    assert data.tendon("cable2").length[0] == pytest.approx(r.length, abs=1e-12)


@pytest.mark.parametrize("name, value", [("elements_per_section", 0), ("timestep", 5e-3), ("timestep", -1.0),
                                         ("hanging_masses", (1.0, 2.0)), ("hanging_masses", (0, 0, -1)),
                                         ("max_tension", 0.0), ("armature_time", float("nan")), ("bogus", 1),
                                         ("gravity", (0.0, 9.81)), ("gravity", (0, 0, 1e3)),
                                         ("secondary_backbones", 1), ("disc_mass", -0.1)])
def test_bad_generator_option_names_the_field(name, value):
    with pytest.raises(ValueError, match=name.split("[")[0]):
        build_spec("paper-7disc", **{name: value})


def test_plain_rod_options_drop_the_secondary_backbones_and_discs():
    """secondary_backbones=False, disc_mass=0: stiffness E·Ip/le, mass ρp·Ap per length, massless discs."""
    r = load_robot("paper-7disc")
    model = build_spec(r, secondary_backbones=False, disc_mass=0.0, gravity=(1.0, 2.0, -3.0)).compile()
    n = r.n_sections * default_elements_per_section(r.n_sections)
    le = r.length / n
    assert model.joint("e1_ball").stiffness[0] == pytest.approx(r.backbone_youngs_modulus * r.backbone_second_moment / le,
                                                                 rel=1e-12)
    chain = sum(model.body(f"e{i}").mass[0] for i in range(1, n + 1))
    assert chain == pytest.approx(r.backbone_density * r.backbone_area * (r.length - le / 2), rel=1e-9)
    assert all(model.body(f"disc{k}").mass[0] == 0.0 for k in range(1, r.n_sections + 1))
    assert model.opt.gravity.tolist() == [1.0, 2.0, -3.0]
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    disc = model.body("disc3").id
    assert data.xipos[disc] == pytest.approx(data.xpos[disc], abs=1e-15)   # a wrench there acts at the centre


# ---- the generated file on its own ---------------------------------------------------------
def _file_model(robot):
    return mujoco.MjModel.from_xml_path(str(model_dir(robot) / "robot.xml"))


@pytest.mark.parametrize("robot", PRESETS)
def test_header_names_generator_and_preset(robot):
    text = (model_dir(robot) / "robot.xml").read_text(encoding="utf-8")
    head = text.split("\n")[1]
    assert head.strip().startswith("<!--") and "models/mjcf.py" in head and f"'{robot}'" in head
    assert "do not edit" in head and "generator defaults" in head
    custom = robot_xml(robot, timestep=1e-3).split("\n")[1]
    assert "'timestep': 0.001" in custom


@pytest.mark.parametrize("robot", PRESETS)
def test_default_classes_carry_the_families(robot):
    """Every joint, robot geom and hole site takes its family's class; the class holds the constants."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring((model_dir(robot) / "robot.xml").read_text(encoding="utf-8"))
    joints = list(root.find("worldbody").iter("joint"))
    assert joints
    assert all(j.get("class") == ("axial" if j.get("name").endswith("_axial") else "ball") for j in joints)
    assert all(g.get("class") == ("disc" if g.get("name").startswith("disc") else "rod")
               for g in root.find("worldbody").iter("geom"))
    assert all(s.get("class") == "hole" for s in root.find("worldbody").iter("site") if s.get("name") != "tip")
    # the constants are written once, in the classes, not per element
    assert not any(j.get("stiffness") for j in root.find("worldbody").iter("joint"))
    model = _file_model(robot)
    built = build_spec(robot).compile()
    assert model.jnt_stiffness == pytest.approx(built.jnt_stiffness, rel=1e-5)   # 6 digits in the XML
    assert model.dof_damping == pytest.approx(built.dof_damping, rel=1e-5)
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)


@pytest.mark.parametrize("robot", PRESETS)
def test_home_and_load_keyframes(robot):
    """home = qpos0; the 500 g key is at rest (it stays put) and bent as the analytic
    constant-curvature model with the same physics (linear E, chord routing eq 5, no
    friction) puts it, to the chain's discretisation error."""
    from estimators import AnalyticModel

    r = load_robot(robot)
    model = _file_model(robot)
    data = mujoco.MjData(model)
    home = model.key("home")
    assert home.qpos == pytest.approx(model.qpos0, abs=0) and np.all(home.ctrl == 0)
    mujoco.mj_resetDataKeyframe(model, data, model.key("load_500g_cable1").id)
    assert data.ctrl[model.actuator("weight1").id] == 0.5
    mujoco.mj_forward(model, data)
    tip0 = data.site("tip").xpos.copy()
    beta = math.acos(data.site("tip").xmat.reshape(3, 3)[2, 2])
    analytic = AnalyticModel(r, modulus="constant", friction=False, routing="chord",
                             hanging_masses=np.array([0.5, 0.0, 0.0])).solve_static(np.zeros(3))
    assert beta == pytest.approx(analytic[0], rel=0.01)   # measured: 0.3 % (3 and 7 discs)
    mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
    assert np.linalg.norm(data.site("tip").xpos - tip0) < 1e-6 * r.length   # at rest: 1 s changes nothing


@pytest.mark.parametrize("robot", PRESETS)
def test_every_actuator_acts(robot):
    """No inert actuator: a control inside its range changes the tendon force of each one."""
    model = _file_model(robot)
    data = mujoco.MjData(model)
    for a in range(model.nu):
        data.ctrl[:] = 0.0
        mujoco.mj_forward(model, data)
        f0 = data.actuator_force[a]
        data.ctrl[a] = 0.5 * model.actuator_ctrlrange[a, 1]
        mujoco.mj_forward(model, data)
        assert abs(data.actuator_force[a] - f0) > 1e-3, model.actuator(a).name


@pytest.mark.parametrize("robot", PRESETS)
def test_declared_sensors_are_the_twins_tip_readout(robot):
    """The file declares exactly the sensors the twin reads, and the twin's tip pose is theirs
    (checked against the site's own pose)."""
    from twin import Twin

    model = _file_model(robot)
    assert sorted(model.sensor(i).name for i in range(model.nsensor)) == ["tip_pos", "tip_quat"]
    tw = Twin.from_robot(robot, hanging_masses=(0.3, 0.0, 0.0), friction=False)
    tw.run(0.05)
    truth = tw.truth()
    tw.forward()                       # the data's own frames at the current state
    site = tw.data.site("tip")
    assert truth.tip_position == pytest.approx(site.xpos, abs=1e-15)
    assert truth.tip_rotation == pytest.approx(site.xmat.reshape(3, 3), abs=1e-12)
