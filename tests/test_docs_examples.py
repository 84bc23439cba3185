"""The scripts the documentation shows run and produce their figures."""
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_docs_example_runs(script, tmp_path):
    subprocess.run([sys.executable, str(EXAMPLES / script), str(tmp_path)], check=True,
                   cwd=tmp_path, capture_output=True)
    if script == "units_workflow.py":
        assert (tmp_path / "units_workflow.png").stat().st_size > 5000
        assert (tmp_path / "hot_spot.h5").exists()
