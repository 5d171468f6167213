"""The documentation covers every public symbol.

The API reference is generated at each build by ``docs/_ext/pcontrol_api.py``; these tests
run that generator (no Sphinx needed, well under a second) and check that its sources
document every name of ``pcontrol.__all__`` and every module. The real build
(``sphinx-build -W -n``, about a minute) is CI's docs step (``.ci/run``), which then runs
this file again with ``PCONTROL_DOCS_BUILD`` pointing at the HTML: every public symbol must
then be in the built reference's inventory (``objects.inv``).
"""

from __future__ import annotations

import importlib
import os
import re
import sys
import zlib
from pathlib import Path

import pytest

import pcontrol

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import pcontrol_api  # noqa: E402

DIRECTIVE = re.compile(r"^\.\. auto(class|exception|function|data):: (\S+)$", re.MULTILINE)


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    return pcontrol_api.write_api(tmp_path_factory.mktemp("api"))


def _kind(obj) -> str:
    if isinstance(obj, type):
        return "exception" if issubclass(obj, BaseException) else "class"
    return "function" if callable(obj) else "data"


def test_every_public_symbol_has_its_page(pages):
    index = pages["index.rst"]
    for name in pcontrol.__all__:
        page = pages.get(f"generated/pcontrol.{name}.rst")
        assert page is not None, f"pcontrol.{name} has no page in the API reference"
        assert ".. currentmodule:: pcontrol" in page
        documented = DIRECTIVE.findall(page)
        assert documented == [(_kind(getattr(pcontrol, name)), name)], (name, documented)
        assert f"<generated/pcontrol.{name}>`" in index, f"pcontrol.{name} not listed"
        assert f"   generated/pcontrol.{name}\n" in index, f"pcontrol.{name} not in the toctree"
    symbol_pages = {p for p in pages if p.startswith("generated/")}
    assert len(symbol_pages) == len(set(pcontrol.__all__))  # no stale page


def test_every_module_has_its_page(pages):
    for modname in pcontrol_api.modules():
        page = pages[f"modules/{modname}.rst"]
        assert f".. automodule:: {modname}\n" in page
        assert f"   modules/{modname}\n" in pages["index.rst"]
    assert "pcontrol.__main__" not in pcontrol_api.modules()  # importing it would run the CLI


def test_module_pages_document_what_the_top_level_does_not(pages):
    """Each object is described once: top-level names on their page, the others on their
    module's page; a module's re-exports are links (Sphinx -W fails on duplicates)."""
    described: dict[str, str] = {}
    for rel, text in pages.items():
        for _, target in DIRECTIVE.findall(text):
            full = target if "." in target else f"pcontrol.{target}"
            assert full not in described, f"{full} described in {rel} and {described[full]}"
            described[full] = rel
    for modname in pcontrol_api.modules():
        module = importlib.import_module(modname)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if name in pcontrol.__all__ and getattr(pcontrol, name) is obj:
                if modname != "pcontrol":
                    assert f"{modname}.{name}" not in described
            elif getattr(obj, "__module__", None) == modname:
                assert f"{modname}.{name}" in described, f"{modname}.{name} undocumented"


def test_compiled_kernels_are_documented_as_functions(pages):
    """A numba dispatcher is not data: ``autodata`` cannot format its signature (Sphinx -W
    fails) and references to it with ``:func:`` would not resolve."""
    from pcontrol.kernels import linalg

    assert pcontrol_api._kind(linalg.cholesky) == "function"
    page = pages["modules/pcontrol.kernels.linalg.rst"]
    assert ".. autofunction:: pcontrol.kernels.linalg.cholesky\n" in page
    assert ".. autodata:: pcontrol.kernels.linalg.JACOBI_MAX\n" in page


def test_aliases_resolve_to_the_documented_name():
    canonical = pcontrol_api.canonical_names()
    assert canonical["pcontrol.model.robot.Robot"] == "pcontrol.Robot"
    assert canonical["pcontrol.model.Robot"] == "pcontrol.Robot"
    assert canonical["pcontrol.distribution.least_motion_error"] == (
        "pcontrol.distribution.fallback.least_motion_error"
    )
    assert canonical["pcontrol.control.DEFAULT_ADAPTATION"] == (
        "pcontrol.control.adaptive.DEFAULT_ADAPTATION"
    )


def test_summaries_are_plain_text():
    text = pcontrol_api.summary(pcontrol.Robot.state)
    assert ":class:" not in text
    assert pcontrol_api.escape_bars("|x| and ``|y|`` and :math:`|z|`") == (
        "\\|x\\| and ``|y|`` and :math:`|z|`"
    )


def _inventory_names(path: Path) -> set[str]:
    """Names of a Sphinx inventory (version 2: four header lines, then zlib)."""
    raw = path.read_bytes()
    header_end = 0
    for _ in range(4):
        header_end = raw.index(b"\n", header_end) + 1
    assert raw.startswith(b"# Sphinx inventory version 2")
    lines = zlib.decompress(raw[header_end:]).decode().splitlines()
    return {line.split(" ", 1)[0] for line in lines}


def test_built_reference_lists_every_symbol():
    built = os.environ.get("PCONTROL_DOCS_BUILD")
    if not built:
        pytest.skip("set PCONTROL_DOCS_BUILD=docs/_build/html after a build (CI's docs step)")
    names = _inventory_names(Path(built) / "objects.inv")
    missing = [n for n in pcontrol.__all__ if f"pcontrol.{n}" not in names]
    assert not missing, f"not in the built reference: {missing}"
    for modname in pcontrol_api.modules():
        assert modname in names, modname
