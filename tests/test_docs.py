"""The documented interface is the built one: docs/fmu.md's variable table is generated from VARIABLES."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_variable_table_in_the_docs_matches_the_fmu():
    result = subprocess.run([sys.executable, str(ROOT / "docs" / "make_variable_table.py"), "--check"],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_variable_of_the_built_fmu_is_documented(fmu_path):
    from fmpy import read_model_description
    text = (ROOT / "docs" / "fmu.md").read_text()
    missing = [v.name for v in read_model_description(str(fmu_path)).modelVariables if f"| `{v.name}` |" not in text]
    assert not missing
