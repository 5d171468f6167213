"""The MJCF export's gaps that mutation testing found (docs/testing.md).

The options and their refusals, what the file says (compiler, solver, contacts off, joint
ranges on or off, masses), sites against MuJoCo's own placement of them, and write_mjcf's
errors.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

import pcontrol
from pcontrol.errors import InvalidInputError, OutputError
from pcontrol.model.mjcf_export import mjcf_joints, mjcf_string, write_mjcf


@pytest.fixture(scope="module")
def seed():
    return pcontrol.load_robot("redundant_2dof")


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
