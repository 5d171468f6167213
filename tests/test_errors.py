"""The exception tree: every error pickles with its attributes, so process pools report it."""

from __future__ import annotations

import importlib
import inspect
import pickle
import pkgutil
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import pcontrol
from pcontrol import errors
from pcontrol.errors import PControlError, UnknownNameError


def _all_error_classes() -> list[type]:
    """Every subclass of PControlError defined anywhere in pcontrol (modules imported first)."""
    for info in pkgutil.walk_packages(pcontrol.__path__, prefix="pcontrol."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)
    found, todo = [], [PControlError]
    while todo:
        cls = todo.pop()
        found.append(cls)
        todo.extend(cls.__subclasses__())
    return sorted(set(found), key=lambda c: c.__name__)


CLASSES = _all_error_classes()


def _instance(cls: type) -> PControlError:
    params = list(inspect.signature(cls.__init__).parameters)[1:]
    if params[:1] == ["message"]:
        return cls("something is wrong", name="x", received=np.arange(3), q=np.ones(2), line=7)
    values = {"kind": "robot", "name": "nope", "valid": ("a", "b"), "where": "here"}
    return cls(*(values.get(p, "v") for p in params if p not in ("args", "kwargs")))


def test_the_tree_is_found():
    names = {c.__name__ for c in CLASSES}
    assert {
        "UnknownNameError",
        "OutputError",
        "SolverNotInstalledError",
        "LoopClosureError",
    } <= names
    assert all(issubclass(getattr(errors, n), PControlError) for n in names if hasattr(errors, n))


@pytest.mark.parametrize("cls", CLASSES, ids=[c.__name__ for c in CLASSES])
def test_every_error_pickles_with_its_attributes(cls):
    error = _instance(cls)
    error.relocate("file.urdf:3", path="file.urdf")
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is cls
    assert str(back) == str(error)
    assert back.args == error.args
    assert back.message == error.message
    assert set(back.context) == set(error.context)
    for key, value in error.context.items():
        assert np.array_equal(
            np.asarray(getattr(back, key), dtype=object), np.asarray(value, dtype=object)
        ), key


def test_unknown_name_error_keeps_kind_name_valid():
    error = UnknownNameError("robot", "nope", ["five_bar", "3rrr"], where="bundled robots")
    back = pickle.loads(pickle.dumps(error))
    assert (back.kind, back.name, back.valid) == ("robot", "nope", ("five_bar", "3rrr"))
    assert str(back) == "unknown robot 'nope' in bundled robots; valid robots: 'five_bar', '3rrr'"
    assert isinstance(back, KeyError)


def test_an_unpicklable_attribute_travels_as_its_text():
    error = PControlError("bad", callback=lambda: None)
    back = pickle.loads(pickle.dumps(error))
    assert isinstance(back.callback, str)
    assert "lambda" in back.callback


def _load(name):
    return pcontrol.load_robot(name)


def test_a_process_pool_reports_the_real_error():
    with ProcessPoolExecutor(max_workers=1) as pool:
        future = pool.submit(_load, "no_such_robot")
        with pytest.raises(UnknownNameError) as info:
            future.result()
    assert info.value.name == "no_such_robot"
    assert "redundant_2dof" in info.value.valid


def test_relocate_prefixes_and_extends():
    error = pcontrol.RobotDescriptionError("bad number", attribute="xyz")
    error.relocate("robot.urdf:12", suffix=" (see the format)", line=12)
    assert str(error) == "robot.urdf:12: bad number (see the format)"
    assert error.line == 12
    assert error.context["line"] == 12
