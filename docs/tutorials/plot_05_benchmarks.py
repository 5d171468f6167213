"""
The benchmarks and how to read them
===================================

Speed is measured by the scripts of ``benchmarks/``, never by timed tests. Each prints a
table, writes JSON (``--json``) with the machine, the versions, the settings and the raw
samples, and has a ``--quick`` mode of a few seconds (what runs here: fewer repetitions
and robots, so the numbers are noisier than the README's, which come from full runs).
"""

# %%
# Running them
# ------------
# They are standalone scripts; each ``--json`` file can be drawn again later by
# :func:`pcontrol.apps.plotting.plot_benchmark_distribution` and
# :func:`~pcontrol.apps.plotting.plot_benchmark_scaling`.

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import pcontrol
from pcontrol.apps import plotting

BENCHMARKS = Path(pcontrol.__file__).resolve().parents[1] / "benchmarks"
out = Path(tempfile.mkdtemp())


def benchmark(script):
    """Run one benchmark in quick mode; its table is printed, its JSON returned."""
    path = out / f"{Path(script).stem}.json"
    done = subprocess.run(
        [sys.executable, script, "--quick", "--json", str(path)],
        cwd=BENCHMARKS,
        capture_output=True,
        text=True,
        check=True,
    )
    print(done.stdout)
    return json.loads(path.read_text())


distribution = benchmark("distribution.py")

# %%
# Redistribution
# --------------
# ``distribution.py`` replays the same recorded problems of the paper's trajectory
# through every method and reports the time per call: the **median** is the typical cost,
# the **90th percentile** (p90) the cost of the slower steps (in the limited scenario,
# those where bounds are active). Read the accuracy columns too: the worst limit violation
# (a rebuilt ``solve_qp`` call with OSQP's default tolerances violates the limits by
# about its tolerance), the difference to the exact bounded solution, and the tracking
# error of the closed loop. A fast method that violates limits is not an option.

plotting.plot_benchmark_distribution(distribution, None)

# %%
# Scaling
# -------
# ``scaling.py`` times a State (kinematics) and a whole controller step on robots of
# growing size and fits a power law t = c n^p. An exponent far below 1 means fixed
# per-call overheads (Python and numpy around Pinocchio's calls) dominate at these sizes.
# ``controller_step.py`` breaks a step into its stages against the "kernel floor", the
# Pinocchio calls alone; ``sweep.py`` is a robustness sweep (16 seeds per cell in the
# README), not a timing.

scaling = benchmark("scaling.py")
plotting.plot_benchmark_scaling(scaling, None)
