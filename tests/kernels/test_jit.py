"""The switch to the numpy path, numba's cache folder, and no recompilation between runs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pcontrol
from pcontrol.kernels import cache_directory

PACKAGE = Path(pcontrol.__file__).resolve().parent


def test_cache_folder_choice(tmp_path):
    """In tree when writable; else the user cache, then the temporary folder; never over
    a NUMBA_CACHE_DIR the user set."""
    package = tmp_path / "site" / "kernels"
    cache = tmp_path / "xdg"
    env = {"HOME": str(tmp_path / "home"), "XDG_CACHE_HOME": str(cache)}
    assert cache_directory(package, env) == ("in_tree", None)
    assert cache_directory(package, {**env, "NUMBA_CACHE_DIR": "/x"}) == ("user", None)

    def not_in(*blocked):
        return lambda folder: not any(folder.is_relative_to(b) for b in blocked)

    how, folder = cache_directory(package, env, not_in(package))
    assert (how, folder) == ("fallback", cache / "pcontrol" / "numba")
    how, folder = cache_directory(package, env, not_in(package, cache))
    assert folder == tmp_path / "home" / ".cache" / "pcontrol" / "numba"
    how, folder = cache_directory(package, env, not_in(package, cache, tmp_path / "home"))
    assert how == "fallback"
    assert folder.name.startswith("pcontrol-numba-")
    assert cache_directory(package, env, lambda folder: False) == ("none", None)


def test_a_folder_under_a_file_is_not_writable(tmp_path):
    """The real probe: a file where the package's __pycache__ should be (as on a
    read-only install, which root would not see through chmod) sends numba elsewhere."""
    package = tmp_path / "kernels"
    package.mkdir()
    (package / "__pycache__").write_text("not a folder")
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache")}
    assert cache_directory(package, env) == ("fallback", tmp_path / "cache" / "pcontrol" / "numba")


def run(code: str, env: dict | None = None, cwd: Path | None = None) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
        cwd=cwd,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


STEP = """
import json, numpy as np, pcontrol
from pcontrol.kernels import JIT_ENABLED, CACHE_DIR
from pcontrol.kernels import control, dynamics, kinematics, linalg
robot = pcontrol.load_robot("redundant_2dof")
ctrl = pcontrol.AdaptiveHybridController(robot, pcontrol.paper_trajectory(), robot.parameters)
res = pcontrol.Simulator(robot, ctrl).run(0.05, check=False)
misses = 0
if JIT_ENABLED:
    for module in (control, dynamics, kinematics, linalg):
        for name in dir(module):
            stats = getattr(getattr(module, name), "stats", None)
            if stats is not None:
                misses += sum(stats.cache_misses.values())
print(json.dumps({"jit": JIT_ENABLED, "ctrl": ctrl.jit, "cache": CACHE_DIR,
                  "misses": misses, "tau": res.tau_a[-1].tolist()}))
"""


def test_no_recompilation_and_the_numpy_switch():
    """Another process loads every kernel from the cache (no compilation); with
    PCONTROL_NO_JIT=1 the numpy path runs and gives the same torques."""
    jit = {"PCONTROL_NO_JIT": "0"}  # whatever this session runs with
    fused = run(STEP, jit)
    if fused["misses"]:  # this environment had not compiled them yet: now it has
        fused = run(STEP, jit)
    assert fused["jit"]
    assert fused["ctrl"]
    assert fused["misses"] == 0
    numpy = run(STEP, {"PCONTROL_NO_JIT": "1"})
    assert not numpy["jit"]
    assert not numpy["ctrl"]
    assert max(abs(a - b) for a, b in zip(fused["tau"], numpy["tau"], strict=True)) < 1e-12


def test_a_read_only_install_caches_in_the_user_folder(tmp_path):
    """The package copied where its kernels' __pycache__ cannot be created: the kernels
    compile into $XDG_CACHE_HOME/pcontrol/numba, and load from there the next time."""
    site = tmp_path / "site"
    shutil.copytree(PACKAGE, site / "pcontrol", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(PACKAGE.parent / "urdf", site / "pcontrol" / "urdf")
    (site / "pcontrol" / "kernels" / "__pycache__").write_text("read-only install")
    env = {
        "PYTHONPATH": str(site),
        "XDG_CACHE_HOME": str(tmp_path / "cache"),
        "NUMBA_CACHE_DIR": "",
        "PCONTROL_NO_JIT": "0",
    }
    code = """
import json, numpy as np
from pcontrol.kernels import CACHE_DIR, linalg
linalg.cholesky(np.eye(2))
stats = linalg.cholesky.stats
print(json.dumps({"cache": CACHE_DIR, "file": linalg.__file__,
                  "hits": sum(stats.cache_hits.values())}))
"""
    first = run(code, env, cwd=tmp_path)
    assert first["file"].startswith(str(site))
    assert Path(first["cache"]) == tmp_path / "cache" / "pcontrol" / "numba"
    assert any(Path(first["cache"]).rglob("*.nbi"))
    assert run(code, env, cwd=tmp_path)["hits"] == 1


def test_jit_true_needs_numba(seed_robot, monkeypatch):
    """With numba off, jit=True is refused and the default is the numpy path."""
    import pcontrol.control.base as base

    monkeypatch.setattr(base, "JIT_ENABLED", False)
    traj, p = pcontrol.paper_trajectory(), seed_robot.parameters
    with pytest.raises(pcontrol.InvalidInputError, match="jit=True needs numba"):
        pcontrol.AdaptiveHybridController(seed_robot, traj, p, jit=True)
    ctrl = pcontrol.AdaptiveHybridController(seed_robot, traj, p)
    assert not ctrl.jit
    ctrl.step(0.0, seed_robot.home, np.zeros(seed_robot.n))
    assert ctrl._fused is None


def test_a_changed_kernel_source_clears_the_cached_kernels(tmp_path):
    """numba keys a kernel's cache on its own file only; the stamp of every source
    clears all cached kernels when any of them changes (and touches nothing else)."""
    from pcontrol.kernels import invalidate_stale

    sources = [tmp_path / "a.py", tmp_path / "b.py"]
    for source in sources:
        source.write_text("x = 1\n")
    folder = tmp_path / "cache"
    folder.mkdir()

    def cached():
        for name in ("a.f-3.py311.nbi", "a.f-3.py311.1.nbc"):
            (folder / name).write_text("compiled")

    cached()
    (folder / "a.cpython-311.pyc").write_text("bytecode")
    assert invalidate_stale(folder, sources)  # no stamp yet
    assert not list(folder.glob("*.nb?"))
    cached()
    assert not invalidate_stale(folder, sources)  # unchanged
    assert len(list(folder.glob("*.nb?"))) == 2
    sources[1].write_text("x = 2\n")
    assert invalidate_stale(folder, sources)
    assert not list(folder.glob("*.nb?"))
    assert (folder / "a.cpython-311.pyc").exists()


def test_the_cache_folder_is_numbas():
    from numba.core.caching import UserProvidedCacheLocator

    from pcontrol.kernels import kernel_cache_folder

    kernels = PACKAGE / "kernels"
    assert kernel_cache_folder(kernels, "") == kernels / "__pycache__"
    subpath = UserProvidedCacheLocator.get_suitable_cache_subpath(str(kernels / "_jit.py"))
    assert kernel_cache_folder(kernels, "/c") == Path("/c") / subpath
