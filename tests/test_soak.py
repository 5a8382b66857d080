"""One simulated hour at 1 ms with the terrain memory active (slow: about 10 minutes; `.ci/run` runs 1 minute).

    .venv/bin/python -m pytest -m slow tests/test_soak.py
"""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.parametrize("path", ["circle", "straight"])
def test_an_hour_of_driving_keeps_memory_flat(fmu_path, path):
    result = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "soak.py"), "--minutes", "60", "--path", path,
                             "--fmu", str(fmu_path), "--check"], capture_output=True, text=True, check=False)
    print(result.stdout)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
