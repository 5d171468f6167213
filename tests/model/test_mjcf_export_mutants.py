"""The MJCF export's gaps that mutation testing found (docs/testing.md).

The options and their refusals, what the file says (compiler, solver, contacts off, joint
ranges on or off, masses), sites against MuJoCo's own placement of them, and write_mjcf's
errors.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

import pcontrol
from pcontrol.errors import InvalidInputError, OutputError
from pcontrol.model.mjcf_export import mjcf_joints, mjcf_string, write_mjcf


def test_what_the_file_says(seed):
    root = etree.fromstring(mjcf_string(seed, solver_tolerance=1e-10).encode())
    assert root.get("model") == "redundant_2dof"
    compiler = root.find("compiler")
    assert (compiler.get("angle"), compiler.get("autolimits")) == ("radian", "true")
    option = root.find("option")
    assert (option.get("solver"), option.get("iterations"), option.get("jacobian")) == (
        "Newton",
        "100",
        "dense",
    )
    assert float(option.get("tolerance")) == 1e-10
    assert option.find("flag").get("contact") == "disable"
    assert root.find("worldbody/body").get("name")
    ranges = [j.get("range") for j in root.iter("joint")]
    assert any(r is not None for r in ranges)
    unlimited = etree.fromstring(mjcf_string(seed, joint_limits=False).encode())
    assert all(j.get("range") is None for j in unlimited.iter("joint"))
    assert "\n  <" in mjcf_string(seed)  # indented
    assert [j.name for j in mjcf_joints(seed)] == list(seed.joint_names)


def test_sites_are_where_pinocchio_puts_the_frames(seed, tmp_path):
    model = mujoco.MjModel.from_xml_string(mjcf_string(seed))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # at qpos0 = the home pose
    pdata = seed.model.createData()
    pin.framesForwardKinematics(seed.model, pdata, seed.home)
    for i in range(model.nsite):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i)
        if not seed.model.existFrame(name):
            continue
        frame = pdata.oMf[seed.model.getFrameId(name)]
        np.testing.assert_allclose(data.site_xpos[i], frame.translation, atol=1e-12)
        np.testing.assert_allclose(data.site_xmat[i].reshape(3, 3), frame.rotation, atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"timestep": 0.0}, "timestep"),
        ({"timestep": 2.0}, "timestep"),
        ({"solref": (0.02,)}, "solref"),
        ({"solref": (0.02, 1e7)}, "solref"),
        ({"solimp": (0.9, 0.95)}, "solimp"),
        ({"joint_limits": "yes"}, "joint_limits"),
        ({"solver_tolerance": 0.0}, "solver_tolerance"),
        ({"solver_tolerance": "a"}, "solver_tolerance"),
    ],
)
def test_options_out_of_range(seed, kwargs, name):
    with pytest.raises(InvalidInputError) as info:
        mjcf_string(seed, **kwargs)
    assert info.value.name == name


def test_options_at_their_bounds(seed):
    root = etree.fromstring(mjcf_string(seed, timestep=1.0, solref=(0.01, 0.5)).encode())
    assert float(root.find("option").get("timestep")) == 1.0
    solrefs = {e.get("solref") for e in root.find("equality")}
    assert solrefs == {"0.01 0.5"}
    with pytest.raises(InvalidInputError) as info:
        mjcf_string("robot")
    assert (info.value.name, info.value.expected) == ("robot", "a pcontrol.Robot")


def test_write_mjcf_errors(seed, tmp_path):
    path = write_mjcf(seed, tmp_path / "seed.xml", timestep=0.002)
    assert float(etree.parse(str(path)).getroot().find("option").get("timestep")) == 0.002
    with pytest.raises(InvalidInputError, match="write_mjcf"):
        write_mjcf(seed, tmp_path / "x.xml", speed=1.0)
    with pytest.raises(InvalidInputError) as info:
        write_mjcf(seed, 3)
    err = info.value
    assert (err.name, err.expected, err.received) == ("path", "str or os.PathLike", "int")
    assert str(err) == "path must be a string or a path, got int"
    target = tmp_path / "missing" / "seed.xml"
    with pytest.raises(OutputError) as info:
        write_mjcf(seed, target)
    err = info.value
    assert err.path == str(target)
    assert err.reason
    assert str(err).startswith(f"cannot write {target}: {err.reason}")


def _chain():
    """A hand-built tree: every joint kind the export writes, bodies named three ways."""
    model = pin.Model()
    model.addBodyFrame("world", 0, pin.SE3.Identity(), 0)  # MuJoCo's world is reserved
    axes = {
        "hinge_x": pin.JointModelRX(),
        "slide_y": pin.JointModelPY(),
        "spin_z": pin.JointModelRUBZ(),
        "hinge_any": pin.JointModelRevoluteUnaligned(np.array([0.6, 0.8, 0.0])),
        "slide_any": pin.JointModelPrismaticUnaligned(np.array([0.0, 0.6, 0.8])),
        "spin_any": pin.JointModelRevoluteUnboundedUnaligned(),  # axis x: not settable
    }
    parent = 0
    bodies = {
        "hinge_x": "arm",
        "slide_y": "slide_any",  # a body named like a later joint
        "spin_z": None,  # no body frame: <joint>_body
        "hinge_any": "arm",  # a name already used: <joint>_body
    }
    for name, joint in axes.items():
        jid = model.addJoint(parent, joint, pin.SE3.Identity(), name)
        if name == "slide_any":  # the body named "slide_any" came first
            assert model.existFrame("slide_any")
        frame = model.addJointFrame(jid, -1)
        body = bodies.get(name, f"link_{name}")
        if body is not None:
            model.addBodyFrame(body, jid, pin.SE3.Identity(), frame)
        parent = jid
    # a body frame on a joint but under another body frame is not the joint's body
    model.addBodyFrame("offset", 6, pin.SE3.Identity(), model.getFrameId("link_spin_any"))
    return model


def test_every_joint_kind_and_body_name():
    from types import SimpleNamespace

    joints = mjcf_joints(SimpleNamespace(model=_chain()))
    expected = [
        ("hinge_x", "hinge", (1.0, 0.0, 0.0), False, "arm"),
        ("slide_y", "slide", (0.0, 1.0, 0.0), False, "slide_any"),
        ("spin_z", "hinge", (0.0, 0.0, 1.0), True, "spin_z_body"),
        ("hinge_any", "hinge", (0.6, 0.8, 0.0), False, "hinge_any_body"),
        ("slide_any", "slide", (0.0, 0.6, 0.8), False, "link_slide_any"),
        ("spin_any", "hinge", (1.0, 0.0, 0.0), True, "link_spin_any"),
    ]
    assert [tuple(j) for j in joints] == expected
    assert all(type(j.unbounded) is bool for j in joints)
    assert all(type(a) is float for j in joints for a in j.axis)


def test_a_joint_kind_the_export_cannot_write():
    from types import SimpleNamespace

    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(InvalidInputError, match="joint 'ball' is a JointModelSpherical") as info:
        mjcf_joints(SimpleNamespace(model=model))
    err = info.value
    assert (err.name, err.received) == ("joint", "JointModelSpherical")
    assert err.expected == "revolute, prismatic or unbounded revolute"


def test_the_default_solver_tolerance(seed):
    option = etree.fromstring(mjcf_string(seed).encode()).find("option")
    assert float(option.get("tolerance")) == 1e-12


def test_unaligned_urdf_axes_are_exported():
    # Pinocchio's URDF reader makes the unaligned joints of axes off x, y and z; the export
    # gives MuJoCo the URDF's axes (it raised AttributeError: JointModel has no axis)
    from types import SimpleNamespace

    joints = "".join(
        f'<joint name="{n}" type="{t}"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<axis xyz="{a}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i, (n, t, a) in enumerate(
            [
                ("r", "revolute", "0 0.6 0.8"),
                ("p", "prismatic", "0.8 0 0.6"),
                ("c", "continuous", "0.6 0.8 0"),
            ]
        )
    )
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    model = pin.buildModelFromXML(f'<robot name="axes">{links}{joints}</robot>')
    written = {
        j.name: (j.kind, j.axis, j.unbounded) for j in mjcf_joints(SimpleNamespace(model=model))
    }
    assert written == {
        "r": ("hinge", pytest.approx((0.0, 0.6, 0.8), abs=1e-15), False),
        "p": ("slide", pytest.approx((0.8, 0.0, 0.6), abs=1e-15), False),
        "c": ("hinge", pytest.approx((0.6, 0.8, 0.0), abs=1e-15), True),
    }


def _unbounded_seed(tmp_path):
    """The seed robot with phi3 an unbounded revolute (q = (cos, sin)), home left to pcontrol."""
    from description_cases import URDF_TEXT, replace

    text = replace(
        URDF_TEXT, '<joint name="phi3" type="revolute">', '<joint name="phi3" type="continuous">'
    )
    text = replace(text, '<pcontrol:joint name="phi3" position="1.3868"/>', "")
    path = tmp_path / "unbounded.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pcontrol.errors.AssemblyModeWarning)
        return pcontrol.load_robot(path)


@pytest.mark.parametrize("name", ["unbounded", "dual_arm"])
def test_sites_at_qpos0_and_at_the_home_key(name, tmp_path):
    # MuJoCo's placement of every site, at qpos0 (the joints' ref) and at the home key,
    # against Pinocchio's at home: unbounded joints' angles, sites' rotated frames
    robot = _unbounded_seed(tmp_path) if name == "unbounded" else pcontrol.load_robot(name)
    if name == "unbounded":
        assert any(j.unbounded for j in mjcf_joints(robot))
    model = mujoco.MjModel.from_xml_string(mjcf_string(robot))
    sites = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)}
    operational = {f.name for f in robot.model.frames if f.type == pin.FrameType.OP_FRAME}
    assert operational <= sites  # every operational frame is a site
    pdata = robot.model.createData()
    pin.framesForwardKinematics(robot.model, pdata, robot.home)
    for qpos in (model.qpos0, model.key_qpos[0]):
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        for i in range(model.nsite):
            frame = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i)
            if robot.model.existFrame(frame):
                placement = pdata.oMf[robot.model.getFrameId(frame)]
                np.testing.assert_allclose(data.site_xpos[i], placement.translation, atol=1e-12)
                xmat = data.site_xmat[i].reshape(3, 3)
                np.testing.assert_allclose(xmat, placement.rotation, atol=1e-12)


@pytest.mark.parametrize(
    ("index", "value", "what", "interval"),
    [
        (1, 1.5, "dmax", "(0, 1)"),
        (2, 1e6 + 0.5, "width", "(0, 1e6]"),
        (4, 1e6 + 0.5, "power", "[1, 1e6]"),
    ],
)
def test_solimp_beyond_mujocos_ranges(seed, index, value, what, interval):
    solimp = [0.9, 0.95, 0.001, 0.5, 2.0]
    solimp[index] = value
    with pytest.raises(InvalidInputError) as info:
        mjcf_string(seed, solimp=solimp)
    err = info.value
    assert (err.name, err.expected, err.received) == ("solimp", f"{what} in {interval}", value)
    solimp[index] = 1e6 if index in (2, 4) else 0.99  # the closed ends are accepted
    mjcf_string(seed, solimp=solimp)


def _fresh():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pcontrol.load_robot("redundant_2dof")


def test_the_inertial_in_full_against_mujocos_reading():
    # an inertia with three distinct products: MuJoCo diagonalises fullinertia (Ixx Iyy
    # Izz Ixy Ixz Iyz); its principal moments and axes must rebuild the tensor
    robot = _fresh()
    j = robot.model.getJointId("phi1")
    tensor = np.array([[0.03, 0.002, -0.003], [0.002, 0.04, 0.004], [-0.003, 0.004, 0.05]])
    robot.model.inertias[j] = pin.Inertia(0.5, np.array([0.2, 0.01, -0.02]), tensor)
    model = mujoco.MjModel.from_xml_string(mjcf_string(robot))
    body = next(
        i
        for i in range(model.nbody)
        if model.jnt_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "phi1")] == i
    )
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.body_iquat[body])
    rotation = rotation.reshape(3, 3)
    rebuilt = rotation @ np.diag(model.body_inertia[body]) @ rotation.T
    np.testing.assert_allclose(rebuilt, tensor, rtol=0, atol=1e-15)
    np.testing.assert_allclose(model.body_ipos[body], [0.2, 0.01, -0.02], atol=1e-15)


def test_massless_bodies_and_empty_ranges_are_not_written():
    robot = _fresh()
    model = robot.model
    j = model.getJointId("phi2")
    model.inertias[j] = pin.Inertia.Zero()
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    iq = model.idx_qs[model.getJointId("phi3")]
    lower[iq] = upper[iq] = 0.5  # a range with equal bounds: not a limit
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    root = etree.fromstring(mjcf_string(robot).encode())
    parent = {j.get("name"): j.getparent() for j in root.iter("joint")}
    assert parent["phi2"].find("inertial") is None
    assert parent["phi1"].find("inertial") is not None
    assert parent["phi3"].find("joint").get("range") is None


def test_the_header_comment_and_the_root_body(seed):
    root = etree.fromstring(mjcf_string(seed).encode())
    assert root[0].text == (
        f" redundant_2dof, written by pcontrol.model.mjcf_export from {seed.source}: bodies "
        "at the assembled home pose, each joint's ref its home value (qpos means pcontrol's q) "
    )
    # the root body keeps the URDF's root link name
    assert [b.get("name") for b in root.find("worldbody")] == ["base"]
    # the sites: the frames that are no joint's body, once each
    assert sorted(s.get("name") for s in root.iter("site")) == [
        "end_effector",
        "tip1",
        "tip2",
        "tip3",
    ]


def test_body_names_stay_unique_after_a_made_up_one():
    # joint a has no body frame (its body is named "a_body"); joint b's body frame is also
    # called "a_body": MuJoCo needs unique body names, so b's body gets the made-up name
    from types import SimpleNamespace

    model = pin.Model()
    model.addBodyFrame("base", 0, pin.SE3.Identity(), 0)
    a = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    model.addJointFrame(a, -1)
    b = model.addJoint(a, pin.JointModelRZ(), pin.SE3.Identity(), "b")
    frame = model.addJointFrame(b, -1)
    model.addBodyFrame("a_body", b, pin.SE3.Identity(), frame)
    joints = mjcf_joints(SimpleNamespace(model=model))
    assert [j.body for j in joints] == ["a_body", "b_body"]
