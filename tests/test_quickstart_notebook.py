"""docs/examples/quickstart.ipynb is stored without outputs and runs top to bottom (nbmake, in a
subprocess with this checkout's sources first on the path); about 20 s here, at most 3 min."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs" / "examples" / "quickstart.ipynb"


def test_notebook_is_stored_without_outputs():
    nb = json.loads(NOTEBOOK.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code and all(c.get("outputs") == [] and c.get("execution_count") is None for c in code)


def test_notebook_runs_to_the_end():
    pytest.importorskip("nbmake", reason="nbmake is not importable (pip install nbmake, in the test extra)")
    pytest.importorskip("gsd.hoomd", reason="the notebook reads a GSD trajectory (pip install gsd)")
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src")] + [p for p in [env.get("PYTHONPATH")] if p])
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--nbmake",
                           "--nbmake-timeout=180", str(NOTEBOOK)], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=240)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
