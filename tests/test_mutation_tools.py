"""scripts/mutation_tools.py: the test order of a mutant, the verdict record kept in git."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def tools():
    spec = importlib.util.spec_from_file_location(
        "mutation_tools", ROOT / "scripts/mutation_tools.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_cheapest_first_orders_files_by_their_tests_time_and_keeps_them_together(tools):
    tests = ["b.py::slow", "a.py::x", "b.py::fast", "c.py::only", "a.py::y"]
    duration = {"b.py::slow": 0.3, "b.py::fast": 0.01, "a.py::x": 0.2, "a.py::y": 0.3}
    # a.py takes 0.5 s, b.py 0.31 s, c.py nothing measured (0 s)
    assert tools.cheapest_first(tests, duration) == [
        "c.py::only",
        "b.py::fast",
        "b.py::slow",
        "a.py::x",
        "a.py::y",
    ]


def _meta(path: Path, codes: dict, hashes: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"exit_code_by_key": codes, "hash_by_function_name": hashes}
    data |= {"durations_by_key": {}, "estimated_durations_by_key": {}}
    path.write_text(json.dumps(data, ensure_ascii=False))


M = "pcontrol/model/state.py"
P = "pcontrol.model.state."


def test_record_then_seed_gives_back_the_verdicts_of_unchanged_functions(tools, tmp_path):
    work, record = tmp_path / "work", tmp_path / "verdicts.json"
    codes = {P + "xǁStateǁdamped__mutmut_1": 1, P + "xǁStateǁdamped__mutmut_2": 0}
    codes |= {P + "x_helper__mutmut_1": None, P + "x_helper__mutmut_10": 33}
    _meta(work / "mutants" / (M + ".meta"), codes, {"xǁStateǁdamped": "h1", "x_helper": "h2"})
    tools.record(work, record)
    kept = tools.load_record(record)
    assert kept[M]["xǁStateǁdamped"] == {"hash": "h1", "n": 2, "exit": {"1": 1, "2": 0}}
    # mutmut numbers a function's mutants 1..n: n is the highest; no verdict, not kept
    assert kept[M]["x_helper"] == {"hash": "h2", "n": 10, "exit": {"10": 33}}
    assert list(kept[M]["x_helper"]["exit"]) == ["10"]

    fresh = tmp_path / "fresh"
    assert tools.seed(fresh, record, [M, "pcontrol/model/robot.py"]) == 3
    meta = json.loads((fresh / "mutants" / (M + ".meta")).read_text())
    assert meta["hash_by_function_name"] == {"xǁStateǁdamped": "h1", "x_helper": "h2"}
    given = {k: v for k, v in meta["exit_code_by_key"].items() if v is not None}
    assert given == {k: v for k, v in codes.items() if v is not None}
    assert len(meta["exit_code_by_key"]) == 2 + 10  # x_helper's 1..10, nine not run
    assert not (fresh / "mutants" / "pcontrol/model/robot.py.meta").exists()
    # after tests were added, the survivors (0, 33) are run again
    assert tools.seed(tmp_path / "retry", record, [M], retry_survivors=True) == 1


def test_record_keeps_an_unchanged_functions_verdict_that_a_run_left_open(tools, tmp_path):
    work, record = tmp_path / "work", tmp_path / "verdicts.json"
    meta = work / "mutants" / (M + ".meta")
    _meta(meta, {P + "x_f__mutmut_1": 1, P + "x_g__mutmut_1": 0}, {"x_f": "a", "x_g": "b"})
    tools.record(work, record)
    # a later run: x_f unchanged but not reached, x_g changed and not reached
    _meta(meta, {P + "x_f__mutmut_1": None, P + "x_g__mutmut_1": None}, {"x_f": "a", "x_g": "c"})
    tools.record(work, record)
    kept = tools.load_record(record)
    assert kept[M] == {
        "x_f": {"hash": "a", "n": 1, "exit": {"1": 1}},
        "x_g": {"hash": "c", "n": 1, "exit": {}},
    }
    results = tools.record_results(kept)
    assert results == {M: {P + "x_f__mutmut_1": 1, P + "x_g__mutmut_1": None}}
    # and the summary reads the record like a run's folder
    assert tools._results(record) == results


def test_a_mutant_name_of_another_module_is_refused(tools, tmp_path):
    work = tmp_path / "work"
    _meta(work / "mutants" / (M + ".meta"), {"pcontrol.model.robot.x_f__mutmut_1": 1}, {})
    with pytest.raises(SystemExit, match=r"not a mutant name of pcontrol/model/state\.py"):
        tools.record(work, tmp_path / "verdicts.json")


def test_a_listed_mutant_counts_only_on_the_source_it_was_classified_on(tools, tmp_path):
    work, stamps = tmp_path / "work", tmp_path / "classified.json"
    meta = work / "mutants" / (M + ".meta")
    names = {P + "x_f__mutmut_1", P + "x_g__mutmut_2"}
    _meta(meta, dict.fromkeys(names, 0), {"x_f": "a", "x_g": "b"})
    base = work / "mutants"
    stamps.write_text(json.dumps({P + "x_f__mutmut_1": "a", P + "x_g__mutmut_2": "old"}))
    good, stale = tools._checked(base, names, stamps)
    assert (good, stale) == ({P + "x_f__mutmut_1"}, {P + "x_g__mutmut_2"})
    tools.record(work, tmp_path / "verdicts.json")  # the record gives the same hashes
    assert tools._checked(tmp_path / "verdicts.json", names, stamps) == (good, stale)
