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


def _modules():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "src" / "fatcosim"
    return root, sorted(p for p in root.rglob("*.py") if "fast_kernel" not in p.parts)


def test_no_module_is_over_700_lines():
    """Issue 20 item 7: modules are split by concept before they pass 700 lines."""
    root, files = _modules()
    long = {str(p.relative_to(root)): n for p in files if (n := len(p.read_text().splitlines())) > 700}
    assert long == {}


def test_the_module_table_of_the_architecture_doc_counts_the_lines_of_every_module():
    """docs/architecture.md's module table lists every module with its `wc -l` line count."""
    import re

    root, files = _modules()
    doc = (root.parents[1] / "docs" / "architecture.md").read_text()
    listed, sub = {}, None
    for m in re.finditer(r"^\| (`([a-z_]+)/`|\(top\)|) \| `([a-z_0-9]+\.py)` \| (\d+) \|", doc, re.M):
        if m.group(1):
            sub = "" if m.group(1) == "(top)" else m.group(2) + "/"
        listed[sub + m.group(3)] = int(m.group(4))
    actual = {str(p.relative_to(root)): len(p.read_text().splitlines()) for p in files}
    assert {k: actual.get(k) for k in listed} == listed  # each listed count is the file's
    unlisted = {k for k in actual if k not in listed and not k.endswith(("__init__.py", "__main__.py"))}
    assert unlisted == set()  # every module is in the table (package __init__s only where they hold code)
