"""The examples run (they are documentation: they must not rot).

They run as scripts (``__main__``, each in its own working directory) in one Python
process outside the test process (tests/script_runner.py): one start-up for all of them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from script_runner import run_batch

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every example's exit status and output, from one run of them all."""
    folders = [tmp_path_factory.mktemp(script.stem) for script in EXAMPLES]
    specs = [{"script": s, "cwd": str(f)} for s, f in zip(EXAMPLES, folders, strict=True)]
    results = run_batch(specs, tmp_path_factory.mktemp("runner"), timeout=900)
    return dict(zip(EXAMPLES, results, strict=True))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script, runs):
    result = runs[script]
    assert result["status"] == 0, result["stderr"][-3000:]
    assert result["stdout"].strip()  # each example prints what it shows


def test_a_failing_example_is_reported(tmp_path):
    """The runner reports a script's failure (status and traceback) and goes on."""
    bad, good = tmp_path / "bad.py", tmp_path / "good.py"
    bad.write_text("raise ValueError('broken example')\n")
    good.write_text("import sys\nprint('ran', sys.argv[1:])\nsys.exit(3)\n")
    results = run_batch(
        [{"script": bad, "cwd": str(tmp_path)}, {"script": good, "argv": ["x"]}], tmp_path
    )
    assert results[0]["status"] == 1
    assert "ValueError: broken example" in results[0]["stderr"]
    assert results[1] == {"status": 3, "stdout": "ran ['x']\n", "stderr": ""}


def test_examples_are_indexed():
    index = (EXAMPLES[0].parent / "README.md").read_text()
    for script in EXAMPLES:
        assert script.name in index
