"""benchmarks/soak_node.py stays runnable: a short soak (issue 21) loses no response and gets
no wrong error code. The full run (1 000 requests) is a benchmark, not part of the tests."""
from __future__ import annotations

import gc
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros


def test_short_soak_loses_nothing(monkeypatch, capsys):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks import soak_node

    monkeypatch.setattr(sys, "argv", ["soak_node", "--requests", "60", "--seed", "3"])
    status = soak_node.main()
    gc.collect()     # its LifecycleNode, before another test makes a 'planner' (conftest.py)
    out = capsys.readouterr().out
    assert status == 0, out
    assert "lost responses: 0" in out and "wrong error codes: 0" in out
