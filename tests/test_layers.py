"""Imports point down the layers of docs/architecture.md: the engine draws no figure itself."""

import subprocess
import sys


def test_the_engine_imports_no_study_module():
    code = ("import sys\n"
            "import fatcosim.engine.batch, fatcosim.engine.results, fatcosim.engine.master, fatcosim.engine.stream\n"
            "import fatcosim.engine.tasks, fatcosim.engine.child, fatcosim.engine.cloop\n"
            "print(sorted(m for m in sys.modules if m.startswith('fatcosim.studies') or m == 'matplotlib'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_control_layer_imports_numpy_only():
    code = ("import sys\n"
            "import fatcosim.control.controller, fatcosim.control.laws, fatcosim.control.sensed\n"
            "print(sorted(m.split('.')[0] for m in sys.modules if m.split('.')[0] in "
            "('fmpy', 'matplotlib', 'dask', 'scipy')) + sorted(m for m in sys.modules if m.startswith("
            "('fatcosim.engine', 'fatcosim.studies', 'fatcosim.plant'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
