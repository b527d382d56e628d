"""scripts/bootstrap's choice of interpreter: a bad MOEA_PLANNER_PYTHON is refused up front.

The check runs before the script touches .venv/, so this test never re-creates it.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

BOOTSTRAP = Path(__file__).resolve().parents[1] / "scripts" / "bootstrap"


def test_bootstrap_refuses_a_missing_interpreter(tmp_path):
    missing = tmp_path / "no-such-python"
    result = subprocess.run(["bash", str(BOOTSTRAP)], capture_output=True, text=True, timeout=60,
                            env={**os.environ, "MOEA_PLANNER_PYTHON": str(missing)})
    assert result.returncode == 2
    assert f"MOEA_PLANNER_PYTHON={missing} is not an executable" in result.stderr
