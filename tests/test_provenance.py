"""Provenance records: versions, commit, command, machine; JSON-serialisable."""

from __future__ import annotations

import importlib.metadata
import json
import subprocess
from pathlib import Path

import pcontrol
from pcontrol.provenance import DEPENDENCIES, provenance


def test_provenance_records_versions_command_and_machine():
    record = provenance(seed=7, command=["pcontrol", "reproduce"])
    assert json.loads(json.dumps(record)) == record
    assert record["pcontrol"] == pcontrol.__version__ == importlib.metadata.version("pcontrol")
    assert set(record["dependencies"]) == set(DEPENDENCIES)
    assert record["dependencies"]["numpy"] == importlib.metadata.version("numpy")
    assert record["dependencies"]["pin"] == importlib.metadata.version("pin")
    assert record["command"] == ["pcontrol", "reproduce"]
    assert record["seed"] == 7
    assert record["machine"]["cpus"] >= 1
    root = Path(pcontrol.__file__).resolve().parent.parent
    if (root / ".git").exists():
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        assert record["git_commit"] == head
        assert isinstance(record["git_dirty"], bool)
