"""Run several scripts as ``__main__`` in one Python process, one after the other.

The examples and the benchmarks' quick modes are tested as scripts, outside the test
process (their warnings, working directory and ``sys.argv`` are their own). Starting a
Python process per script costs about 1.5 s of imports (Pinocchio, numba's cached
kernels) before the script does anything; this runner pays it once for a batch:

    python tests/script_runner.py SPEC.json RESULTS.json

``SPEC.json`` is a list of ``{"script": path, "argv": [...], "cwd": path}``;
``RESULTS.json`` gets, per script, its exit status (0 when it returned, the
``SystemExit`` code, or 1 with the traceback when it raised), its stdout and stderr.
A script's failure does not stop the others.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import runpy
import subprocess
import sys
import traceback
from pathlib import Path


def run_one(script: str, argv: list[str], cwd: str) -> dict:
    """Run ``script`` as ``__main__`` with ``argv`` in ``cwd``; its status and output."""
    out, err = io.StringIO(), io.StringIO()
    here, path, modules = os.getcwd(), list(sys.path), set(sys.modules)
    status = 0
    try:
        os.chdir(cwd)
        sys.argv = [script, *argv]
        sys.path.insert(0, str(Path(script).resolve().parent))  # as `python script` does
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                runpy.run_path(script, run_name="__main__")
            except SystemExit as exc:
                code = exc.code
                status = code if isinstance(code, int) else (0 if code is None else 1)
                if not isinstance(code, (int, type(None))):
                    print(code, file=sys.stderr)
            except BaseException:  # reported as the script's failure, the others go on
                status = 1
                traceback.print_exc()
    finally:
        os.chdir(here)
        sys.path[:] = path
        folder = Path(script).resolve().parent
        for name in set(sys.modules) - modules:  # the script's own modules (e.g. _common)
            file = getattr(sys.modules[name], "__file__", None)
            if file and Path(file).resolve().parent == folder:
                del sys.modules[name]
        if "matplotlib.pyplot" in sys.modules:
            sys.modules["matplotlib.pyplot"].close("all")
    return {"status": status, "stdout": out.getvalue(), "stderr": err.getvalue()}


def run_batch(
    scripts: list[dict], tmp_path: Path, env: dict[str, str] | None = None, timeout: float = 900
) -> list[dict]:
    """Run ``scripts`` (the spec above) in one fresh Python process; their results."""
    spec, results = tmp_path / "scripts.json", tmp_path / "results.json"
    spec.write_text(json.dumps([{**s, "script": str(s["script"])} for s in scripts]))
    proc = subprocess.run(
        [sys.executable, __file__, str(spec), str(results)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )
    if proc.returncode != 0:
        raise RuntimeError(f"the script runner failed:\n{proc.stderr[-3000:]}")
    return json.loads(results.read_text())


def main() -> None:
    spec_path, results_path = sys.argv[1:3]
    spec = json.loads(Path(spec_path).read_text())
    results = [run_one(s["script"], s.get("argv", []), s.get("cwd", os.getcwd())) for s in spec]
    Path(results_path).write_text(json.dumps(results))


if __name__ == "__main__":
    main()
