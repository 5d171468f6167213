"""Helpers of scripts/mutation.sh: the modules to mutate, a scratch project, the summary.

``python scripts/mutation_tools.py modules [--base REF] [PATH ...]``
    The core modules named (files or folders), or those changed since ``REF``'s merge-base.
``python scripts/mutation_tools.py prepare WORK MODULE ...``
    A copy of the project in ``WORK`` whose ``[tool.mutmut]`` mutates only ``MODULE ...``
    against their own tests (:data:`TESTS`).
``python scripts/mutation_tools.py recheck WORK [--own-tests] [--names FILE]``
    Every surviving mutant re-run against the whole test selection (mutmut runs only the
    tests that called the mutated function, and a session fixture's calls count for the
    first test that asked for it); ``--own-tests``: against the module's own test files
    (``tests/<subpackage>/test_<module>*.py``) only, much faster; ``--names FILE``: only
    the survivors named in FILE (one a line).
``python scripts/mutation_tools.py save WORK RESULTS``
    A run's verdicts and its survivors' diffs kept in ``RESULTS`` (runs accumulate).
``python scripts/mutation_tools.py record WORK [RECORD]``
    A run's verdicts added to the record kept in git (``docs/mutation-verdicts.json``):
    per module and function, the function's source hash and its mutants' exit codes.
``python scripts/mutation_tools.py seed WORK MODULE ... [--retry-survivors]``
    The recorded verdicts of ``MODULE ...`` given to a fresh work copy: mutmut keeps those
    of the functions whose source is unchanged and runs only the rest, so a full run of
    the core can be done piece by piece, across machines.
``python scripts/mutation_tools.py mutmut ARG ...``
    ``mutmut ARG ...`` with each mutant's tests run cheapest file first, fastest test
    first within a file (:func:`cheapest_first`): a killed mutant costs its fastest
    failing test, not the whole list in mutmut's arbitrary (set) order.
``python scripts/mutation_tools.py stamp [BASE]``
    Every mutant docs/testing.md lists, stamped with its function's source hash in
    ``BASE`` (default the record) into ``docs/mutation-classified.json``: run once the
    listed mutants were checked against their current changes.
``python scripts/mutation_tools.py summary BASE [--list]``
    Per module of ``BASE`` (a run's ``WORK/mutants``, ``RESULTS``, or the record): killed,
    survived, equivalent (the mutants listed in docs/testing.md and stamped on their
    function's current source), the score over the non-equivalent ones; ``--list`` prints
    the changes of the survivors docs/testing.md does not explain.
    Exit status 1 when there are such survivors.

The run itself is ``mutmut run`` in ``WORK`` (scripts/mutation.sh). Documented in
docs/testing.md.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = ("pcontrol/model", "pcontrol/distribution", "pcontrol/control", "pcontrol/simulation")
TESTS = {
    "pcontrol/model": ["tests/model"],
    "pcontrol/distribution": ["tests/distribution"],
    "pcontrol/control": ["tests/control"],
    "pcontrol/simulation": ["tests/simulation"],
}
"""The tests each core subpackage's mutants run against (mutmut narrows them per mutant)."""
EXTRA_TESTS = {
    # the compiled kinematics' binding is tested with the kernels it feeds
    "pcontrol/model/fused.py": ["tests/kernels/test_kinematics.py"],
}
"""Tests outside its subpackage's folder that a module's mutants also run against."""
EQUIVALENT = re.compile(r"`(pcontrol\.[\w.ǁ]+__mutmut_\d+)`")
KILLED = {1, 3}
SURVIVED = {0, 5, 33}  # survived, or no test called the mutated function


def _core_module(path: str) -> bool:
    return path.endswith(".py") and any(path.startswith(c + "/") for c in CORE)


def modules(paths: list[str], base: str) -> list[str]:
    """The core modules of ``paths`` (files or folders), else those changed since ``base``.

    Args:
        paths: Module files or folders, relative to the project root.
        base: A git reference; the changes since its merge-base with HEAD count (the work
            tree's included).

    Returns:
        Sorted module paths (``pcontrol/<subpackage>/<module>.py``).
    """
    found: set[str] = set()
    if paths:
        for given in paths:
            path = Path(given)
            path = path.resolve().relative_to(ROOT) if path.is_absolute() else path
            full = ROOT / path
            if full.is_dir():
                found |= {str(p.relative_to(ROOT)) for p in full.rglob("*.py")}
            elif full.is_file():
                found.add(str(path))
            else:
                sys.exit(f"mutation: no such module or folder: {given}")
        rejected = sorted(p for p in found if not _core_module(p))
        if rejected:
            sys.exit(f"mutation: not a core module ({', '.join(CORE)}): {', '.join(rejected)}")
    else:
        merge_base = _git("merge-base", "HEAD", base).strip()
        changed = _git("diff", "--name-only", merge_base, "--", *CORE).split()
        changed += _git("ls-files", "--others", "--exclude-standard", "--", *CORE).split()
        found = {p for p in changed if _core_module(p) and (ROOT / p).is_file()}
    return sorted(p for p in found if not p.endswith("__init__.py"))


def _git(*args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout


def tests_of(module_paths: list[str]) -> list[str]:
    """The tests of ``module_paths`` (:data:`TESTS`, :data:`EXTRA_TESTS`), in a stable order."""
    selected: list[str] = []
    for path in module_paths:
        for tests in TESTS[str(Path(path).parent)] + EXTRA_TESTS.get(path, []):
            if tests not in selected:
                selected.append(tests)
    return selected


def prepare(work: Path, module_paths: list[str]) -> None:
    """Copy the project (tracked and untracked, not ignored) to ``work`` and configure it.

    ``work/mutants`` (mutmut's results) is removed; the copy's ``[tool.mutmut]`` mutates
    only ``module_paths`` and selects their tests.
    """
    if work.exists():
        shutil.rmtree(work)
    listed = _git("ls-files", "-z", "--cached", "--others", "--exclude-standard").split("\0")
    for name in filter(None, listed):
        source = ROOT / name
        if source.is_file():
            target = work / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)  # keeps mtimes: numba's cache stays valid
    pyproject = work / "pyproject.toml"
    text = pyproject.read_text()
    start = text.index("[tool.mutmut]")
    end = text.find("\n[", start + 1)
    section = text[start : len(text) if end < 0 else end + 1]
    section = _set_key(section, "only_mutate", module_paths)
    section = _set_key(section, "pytest_add_cli_args_test_selection", tests_of(module_paths))
    pyproject.write_text(text.replace(text[start : len(text) if end < 0 else end + 1], section))


def _set_key(section: str, key: str, values: list[str]) -> str:
    pattern = re.compile(rf"^{key} = \[.*?\]\n", re.MULTILINE | re.DOTALL)
    if not pattern.search(section):
        sys.exit(f"mutation: pyproject.toml's [tool.mutmut] has no {key}")
    return pattern.sub(lambda _m: f"{key} = {json.dumps(values)}\n", section, count=1)


def read_meta(meta: Path) -> dict:
    """A mutmut ``.meta`` file; read again when a running mutmut was writing it."""
    for _ in range(50):
        try:
            return json.loads(meta.read_text())
        except json.JSONDecodeError:
            time.sleep(0.1)
    return json.loads(meta.read_text())


def _results(base: Path) -> dict[str, dict[str, int | None]]:
    """Exit code per mutant, per module, from the ``.meta`` files under ``base``.

    ``base`` may also be the record (:data:`RECORD`, a ``.json`` file).
    """
    if base.suffix == ".json":
        return record_results(load_record(base))
    found = {}
    for meta in sorted(base.glob("pcontrol/**/*.py.meta")):
        module = str(meta.relative_to(base))[: -len(".meta")]
        found[module] = read_meta(meta)["exit_code_by_key"]
    return found


def save(work: Path, results: Path) -> None:
    """Keep a run's verdicts and its survivors' diffs in ``results`` (one file per module).

    ``results`` accumulates the runs (a module's last run counts):
    ``summary --results`` scores them all.
    """
    for module, codes in _results(work / "mutants").items():
        target = results / (module + ".meta")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(work / "mutants" / (module + ".meta"), target)
        survivors = [n for n, c in codes.items() if c in SURVIVED]
        diffs = subprocess.run(
            [sys.executable, "-c", _SHOW, *survivors],
            cwd=work,
            capture_output=True,
            text=True,
            check=False,
        )
        (results / (module + ".survivors")).write_text(diffs.stdout + diffs.stderr)


RECORD = ROOT / "docs" / "mutation-verdicts.json"
"""The verdicts of every mutant run so far, kept in git (:func:`record`, :func:`seed`)."""
_MUTANT = re.compile(r"^(?P<function>.+)__mutmut_(?P<number>\d+)$")


def _split(module: str, name: str) -> tuple[str, str]:
    """``(function, number)`` of mutant ``name`` of ``module`` (``pcontrol/x/y.py``)."""
    prefix = module.replace("/", ".")[: -len(".py")] + "."
    match = _MUTANT.match(name[len(prefix) :]) if name.startswith(prefix) else None
    if match is None:
        sys.exit(f"mutation: {name} is not a mutant name of {module}")
    return match["function"], match["number"]


def load_record(path: Path) -> dict[str, dict[str, dict]]:
    """The record at ``path``: per module, per function, its source hash and verdicts.

    ``{module: {function: {"hash": str, "n": its mutants, "exit": {number: exit code}}}}``
    (mutmut numbers a function's mutants 1 to n; those without a verdict are absent);
    empty when ``path`` does not exist.
    """
    if not path.exists():
        return {}
    return json.loads(path.read_text())["modules"]


def record_results(record: dict[str, dict[str, dict]]) -> dict[str, dict[str, int | None]]:
    """The record's verdicts as :func:`_results` gives a run's: exit code per mutant name.

    None for the mutants not run.
    """
    found: dict[str, dict[str, int | None]] = {}
    for module, functions in sorted(record.items()):
        prefix = module.replace("/", ".")[: -len(".py")] + "."
        found[module] = {
            f"{prefix}{function}__mutmut_{number}": entry["exit"].get(str(number))
            for function, entry in functions.items()
            for number in range(1, entry["n"] + 1)
        }
    return found


STAMPS = ROOT / "docs" / "mutation-classified.json"
"""The source hash of each listed mutant's function when it was classified (:func:`stamp`)."""


def _hashes(base: Path) -> dict[str, str]:
    """The source hash of every function (by its mutants' name prefix) under ``base``."""
    if base.suffix == ".json":
        modules = {m: {f: e["hash"] for f, e in fs.items()} for m, fs in load_record(base).items()}
    else:
        modules = {
            str(meta.relative_to(base))[: -len(".meta")]: read_meta(meta).get(
                "hash_by_function_name", {}
            )
            for meta in sorted(base.glob("pcontrol/**/*.py.meta"))
        }
    return {
        module.replace("/", ".")[: -len(".py")] + "." + function: digest
        for module, functions in modules.items()
        for function, digest in functions.items()
    }


def _function_of(name: str) -> str:
    """``pcontrol.x.y.f`` of the mutant ``pcontrol.x.y.f__mutmut_N``."""
    return name.rsplit("__mutmut_", 1)[0]


def stamp(base: Path, path: Path = STAMPS) -> int:
    """Stamp every mutant docs/testing.md lists with its function's current source hash.

    Run after the listed mutants were checked against their current changes: a listed
    mutant whose function changed later (its number may now name another change) no
    longer counts as explained (:func:`summary`) until it is checked and stamped again.

    Returns:
        The number of listed mutants stamped (those of functions ``base`` knows).
    """
    hashes = _hashes(base)
    names = listed("equivalent") | listed("survived")
    stamps = {n: hashes[_function_of(n)] for n in sorted(names) if _function_of(n) in hashes}
    path.write_text(json.dumps(stamps, indent=0, ensure_ascii=False) + "\n", encoding="utf-8")
    return len(stamps)


def _checked(base: Path, names: set[str], path: Path = STAMPS) -> tuple[set[str], set[str]]:
    """``names`` split into those stamped with their function's current hash, and the rest."""
    stamps = json.loads(path.read_text()) if path.exists() else {}
    hashes = _hashes(base)
    good = {n for n in names if n in stamps and stamps[n] == hashes.get(_function_of(n))}
    return good, names - good


def _number(item: tuple[str, int]) -> int:
    return int(item[0])


def record(work: Path, path: Path) -> None:
    """Add a run's verdicts (``work/mutants``) to the record at ``path``.

    A module the run mutated is replaced by the run's view of it: its functions' current
    hashes and verdicts, an earlier verdict kept where the run left a mutant of an
    unchanged function without one. Other modules are kept as they are.
    """
    kept = load_record(path)
    for meta in sorted((work / "mutants").glob("pcontrol/**/*.py.meta")):
        module = str(meta.relative_to(work / "mutants"))[: -len(".meta")]
        data = read_meta(meta)
        old = kept.get(module, {})
        functions: dict[str, dict] = {
            function: {"hash": digest, "n": 0, "exit": {}}
            for function, digest in sorted(data["hash_by_function_name"].items())
        }
        for name, code in data["exit_code_by_key"].items():
            function, number = _split(module, name)
            entry = functions.setdefault(function, {"hash": None, "n": 0, "exit": {}})
            entry["n"] = max(entry["n"], int(number))
            if code is None and old.get(function, {}).get("hash") == entry["hash"]:
                code = old[function]["exit"].get(number)
            if code is not None:
                entry["exit"][number] = code
        kept[module] = functions
    lines = ['{"about": "mutmut verdicts per core module and function (docs/testing.md)",']
    lines.append(' "modules": {')
    modules_text = []
    for module, functions in sorted(kept.items()):
        rows = [
            f"  {json.dumps(function, ensure_ascii=False)}: "
            + json.dumps(
                {
                    "hash": e["hash"],
                    "n": e["n"],
                    "exit": dict(sorted(e["exit"].items(), key=_number)),
                },
                ensure_ascii=False,
                separators=(",", ":"),
            )
            for function, e in sorted(functions.items())
        ]
        modules_text.append(f" {json.dumps(module)}: {{\n" + ",\n".join(rows) + "\n }")
    lines.append(",\n".join(modules_text))
    lines.append("}}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def seed(work: Path, path: Path, modules_: list[str], retry_survivors: bool = False) -> int:
    """Give a fresh work copy the recorded verdicts of ``modules_``, so mutmut skips them.

    Writes mutmut's ``.meta`` file of each module: mutmut keeps the verdicts of the
    functions whose source hash is unchanged and runs the mutants left without one (new
    or changed functions).

    Args:
        work: A work copy from :func:`prepare` (before ``mutmut run``).
        path: The record (:data:`RECORD`).
        modules_: The modules of the run.
        retry_survivors: Leave the survivors without a verdict, so they are run again
            (after tests were added).

    Returns:
        The number of verdicts given.
    """
    kept = load_record(path)
    results = record_results(kept)
    given = 0
    for module in modules_:
        if module not in kept:
            continue
        codes = {
            name: (None if retry_survivors and code in SURVIVED else code)
            for name, code in results[module].items()
        }
        given += sum(code is not None for code in codes.values())
        meta = work / "mutants" / (module + ".meta")
        meta.parent.mkdir(parents=True, exist_ok=True)
        meta.write_text(
            json.dumps(
                {
                    "exit_code_by_key": codes,
                    "hash_by_function_name": {f: e["hash"] for f, e in kept[module].items()},
                    "durations_by_key": {},
                    "estimated_durations_by_key": {},
                },
                ensure_ascii=False,
            )
        )
    return given


def listed(section: str) -> set[str]:
    """The mutants docs/testing.md lists between ``<!-- section -->`` and ``<!-- /section -->``.

    ``equivalent``: mutants that change no behaviour (left out of the score);
    ``survived``: mutants not killed, each with its reason (they count against the score).
    """
    text = (ROOT / "docs" / "testing.md").read_text()
    names: set[str] = set()
    for part in text.split(f"<!-- {section} -->")[1:]:
        names |= set(EQUIVALENT.findall(part.split(f"<!-- /{section} -->", 1)[0]))
    return names


def own_tests(work: Path, module: str) -> list[str]:
    """The test files of ``module`` in ``work``: ``tests/<subpackage>/test_<module>*.py``.

    With :data:`EXTRA_TESTS`; empty when the module has no test file of its own.
    """
    path = Path(module)
    folder = Path(TESTS[str(path.parent)][0])
    found = sorted(str(f.relative_to(work)) for f in (work / folder).glob(f"test_{path.stem}*.py"))
    return found + (EXTRA_TESTS.get(module, []) if found else [])


def recheck(work: Path, timeout: float, own: bool = False, names: set[str] | None = None) -> None:
    """Re-run each survivor against the whole test selection; record the kills.

    As mutmut does: the tests are imported once, then one forked process per mutant runs
    them with that mutant active (stopping at the first failure).

    Args:
        work: The work copy of a run (:func:`prepare`, then ``mutmut run``).
        timeout: Seconds one mutant's tests may take [s] (then it counts as killed).
        own: Run each module's survivors against the module's own test files only
            (:func:`own_tests`; the whole selection for a module without any): much
            faster on ``tests/model`` (~7,000 tests, 18 s a survivor), at the price of
            missing a kill by another module's tests.
        names: Only these survivors (e.g. those that new tests aim at).
    """
    work = work.resolve()  # the tests run from work/mutants
    selection = _toml_list(work / "pyproject.toml", "pytest_add_cli_args_test_selection")
    results = _results(work / "mutants")
    survivors = [
        (module, n)
        for module, codes in results.items()
        for n, c in codes.items()
        if c in SURVIVED and (names is None or n in names)
    ]
    if not survivors:
        return
    tests_by_module = {
        module: (own_tests(work, module) if own else []) or selection
        for module in {m for m, _ in survivors}
    }
    os.chdir(work / "mutants")
    sys.path.insert(0, os.getcwd())
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != ROOT]
    import pytest
    from mutmut.mutation.trampoline import set_mutant_under_test

    options = ["-x", "-q", "-p", "no:cacheprovider", "--rootdir=."]
    pytest.main(["--collect-only", "-qq", *options[1:], *selection])

    def run(name: str, tests: list[str]) -> int:
        pid = os.fork()
        if pid == 0:  # the child: the mutant on, the tests, the verdict as exit status
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            set_mutant_under_test(name)
            signal.alarm(int(timeout))
            os._exit(int(pytest.main([*options, *tests])))
        return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])

    for tests in {tuple(t) for t in tests_by_module.values()}:
        if run("", list(tests)) != 0:
            sys.exit(f"mutation: {' '.join(tests)} fail without a mutant; recheck stopped")
    killed = set()
    for i, (module, name) in enumerate(survivors, 1):
        code = run(name, tests_by_module[module])
        verdict = "killed" if code != 0 else "survived"
        print(f"    [{i}/{len(survivors)}] {name}: {verdict} (recheck)", flush=True)
        if code != 0:
            killed.add(name)
    for module, codes in results.items():
        meta = work / "mutants" / (module + ".meta")
        data = read_meta(meta)
        for name in killed & set(codes):
            data["exit_code_by_key"][name] = 1
        meta.write_text(json.dumps(data))


def _toml_list(pyproject: Path, key: str) -> list[str]:
    import tomllib

    return list(tomllib.loads(pyproject.read_text())["tool"]["mutmut"][key])


def _markdown_table(rows: list[tuple[str, Counter[str]]]) -> None:
    """docs/testing.md's table: a row per module, per subpackage (bold), the core."""
    keys = ("killed", "equivalent", "survived", "not run")

    def row(label: str, c: Counter[str], bold: bool = False) -> str:
        live = c["killed"] + c["survived"]
        score = f"{100.0 * c['killed'] / live:.1f} %" if live else "-"
        score = f"**{score}**" if bold else score
        cells = " | ".join(str(c[k]) for k in keys)
        return f"| {label} | {sum(c[k] for k in keys)} | {cells} | {score} |"

    print("| module | mutants | killed | equivalent | survived | not run | score |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    groups: dict[str, Counter[str]] = {}
    for module, c in rows[:-1]:
        print(row(f"`{module}`", c))
        groups.setdefault(str(Path(module).parent), Counter()).update(c)
    for group, c in groups.items():
        print(row(f"**{group}/**", c, bold=True))
    print(row("**the core**", rows[-1][1], bold=True))


def summary(base: Path, markdown: bool = False) -> list[str]:
    """Print the score per module of the verdicts under ``base``.

    A listed mutant counts as equivalent or explained only while its function's source is
    the one it was classified on (:func:`stamp`).

    Returns:
        The survivors that docs/testing.md does not explain.
    """
    equivalent, stale_equivalent = _checked(base, listed("equivalent"))
    explained, stale_explained = _checked(base, listed("survived"))
    rows = []
    unexplained = []
    total: Counter[str] = Counter()
    for module, codes in _results(base).items():
        count: Counter[str] = Counter()
        for name, code in codes.items():
            if code in SURVIVED and name in equivalent:
                count["equivalent"] += 1
            elif code in SURVIVED:
                count["survived"] += 1
                if name not in explained:
                    unexplained.append(name)
            elif code is None:
                count["not run"] += 1
            else:  # killed, or a timeout or a crash: the mutant was detected
                count["killed"] += 1
        total += count
        rows.append((module, count))
    rows.append(("total", total))
    if markdown:
        _markdown_table(rows)
    else:
        print(f"{'module':42} {'mutants':>7} {'killed':>7} {'equiv.':>7} {'surv.':>7} {'score':>7}")
    for module, c in [] if markdown else rows:
        live = c["killed"] + c["survived"]
        score = f"{100.0 * c['killed'] / live:.1f}%" if live else "-"
        print(
            f"{module:42} {sum(c.values()):7d} {c['killed']:7d} {c['equivalent']:7d} "
            f"{c['survived']:7d} {score:>7}"
            + (f"  ({c['not run']} not run)" if c["not run"] else "")
        )
    found = _results(base)
    survivors = {n for codes in found.values() for n, c in codes.items() if c in SURVIVED}
    unchecked = sorted((stale_equivalent | stale_explained) & survivors)
    if unchecked:
        print(
            f"docs/testing.md lists {len(unchecked)} of these survivors from before their "
            "function changed (their numbers may name other changes now): counted as not "
            "explained until checked and stamped (mutation_tools.py stamp)"
        )
    return unexplained


def cheapest_first(tests: list[str], duration: dict[str, float]) -> list[str]:
    """Order a mutant's tests so that ``pytest -x`` stops as early as it can.

    Files are ordered by the time their selected tests take, and each file's tests by
    their own time (mutmut's clean run measured both); a file's tests stay together, so
    its module fixtures are built once.

    Args:
        tests: pytest node ids (``path::name[params]``).
        duration: Seconds each test took in mutmut's clean run [s]; unknown ones count 0.

    Returns:
        The same node ids, reordered.
    """
    by_file: dict[str, list[str]] = {}
    for test in tests:
        by_file.setdefault(test.split("::", 1)[0], []).append(test)
    files = sorted(by_file.values(), key=lambda ts: sum(duration.get(t, 0.0) for t in ts))
    return [t for ts in files for t in sorted(ts, key=lambda t: duration.get(t, 0.0))]


def run_mutmut(args: list[str]) -> None:
    """``mutmut ARG ...``, each mutant's tests ordered by :func:`cheapest_first`."""
    from mutmut.__main__ import cli
    from mutmut.runners import harness

    regular_run = harness.PytestRunner._pytest_args_regular_run

    def ordered(self: harness.PytestRunner, tests: list[str]) -> list[str]:
        return regular_run(self, cheapest_first(list(tests), harness.state().duration_by_test))

    harness.PytestRunner._pytest_args_regular_run = ordered  # type: ignore[method-assign]
    sys.argv = ["mutmut", *args]
    cli()


def print_diffs(base: Path, names: list[str]) -> None:
    """The changed lines of each mutant in ``names``, from the saved ``.survivors`` files."""
    wanted = set(names)
    for file in sorted(base.glob("pcontrol/**/*.py.survivors")):
        blocks = re.split(r"^# (pcontrol\.\S+)\n", file.read_text(), flags=re.MULTILINE)
        for name, diff in zip(blocks[1::2], blocks[2::2], strict=True):
            if name in wanted:
                changed = [
                    line.strip()
                    for line in diff.splitlines()
                    if line[:1] in "+-" and not line.startswith(("+++", "---"))
                ]
                print(f"{name}: {' | '.join(changed)}")


_SHOW = """
import sys
from mutmut.mutation.diff_apply import get_diff_for_mutant
for name in sys.argv[1:]:
    print(f"# {name}")
    print(get_diff_for_mutant(name))
"""


def main() -> None:
    """The command line (see the module's docstring)."""
    if sys.argv[1:2] == ["mutmut"]:
        run_mutmut(sys.argv[2:])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("modules")
    p.add_argument("--base", default="main")
    p.add_argument("paths", nargs="*")
    p = sub.add_parser("prepare")
    p.add_argument("work", type=Path)
    p.add_argument("modules", nargs="+")
    p = sub.add_parser("recheck")
    p.add_argument("work", type=Path)
    p.add_argument("--timeout", type=float, default=300.0)
    p.add_argument(
        "--own-tests", action="store_true", help="each module's own test files only (faster)"
    )
    p.add_argument("--names", type=Path, help="a file of survivors' names, one a line: only these")
    p = sub.add_parser("save")
    p.add_argument("work", type=Path)
    p.add_argument("results", type=Path)
    p = sub.add_parser("record")
    p.add_argument("work", type=Path)
    p.add_argument("record", type=Path, nargs="?", default=RECORD)
    p = sub.add_parser("seed")
    p.add_argument("work", type=Path)
    p.add_argument("modules", nargs="+")
    p.add_argument("--record", type=Path, default=RECORD)
    p.add_argument("--retry-survivors", action="store_true")
    p = sub.add_parser("stamp")
    p.add_argument("base", type=Path, nargs="?", default=RECORD)
    p = sub.add_parser("summary")
    p.add_argument("base", type=Path, help="a run's mutants/ folder, or the saved results")
    p.add_argument("--list", action="store_true", help="print each unexplained survivor's diff")
    p.add_argument("--markdown", action="store_true", help="the table of docs/testing.md")
    args = parser.parse_args()
    if args.command == "modules":
        for path in modules(args.paths, args.base):
            print(path)
    elif args.command == "prepare":
        prepare(args.work, args.modules)
    elif args.command == "recheck":
        names = set(args.names.read_text().split()) if args.names else None
        recheck(args.work, args.timeout, args.own_tests, names)
    elif args.command == "save":
        save(args.work, args.results)
    elif args.command == "stamp":
        print(f"    {stamp(args.base)} listed mutants stamped with their function's hash")
    elif args.command == "record":
        record(args.work, args.record)
    elif args.command == "seed":
        given = seed(args.work, args.record, args.modules, args.retry_survivors)
        print(f"    {given} verdicts from {args.record.name} kept (their functions unchanged)")
    else:
        unexplained = summary(args.base, args.markdown)
        if unexplained and args.list:
            print_diffs(args.base, unexplained)
        if unexplained:
            print(f"{len(unexplained)} survivors not explained in docs/testing.md")
            sys.exit(1)


if __name__ == "__main__":
    main()
