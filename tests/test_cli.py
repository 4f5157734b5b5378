"""The fatcosim command line: help, run outputs, exit statuses, error messages."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fatcosim.cli import main
from fatcosim.engine.results import read_csv
from fatcosim.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parents[1]
S40K = str(ROOT / "scenarios" / "paper" / "4.1_ke40k.toml")
REQUIRED_COLUMNS = {"time", "x", "y", "x_d", "y_d", "x_e", "k_e", "f_e", "f_d", "e_f", "tau1", "tau2", "contact"}
REQUIRED_METRICS = {"max_abs_ef", "rms_ef", "max_abs_ef_contact", "max_abs_ey", "t_contact", "stable",
                    "steps", "wall_s"}


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["build", "--help"]])
def test_help_reads_like_the_docs(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "usage: fatcosim" in out and "exit status" in out


def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "fatcosim.cli", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("fatcosim ")


def test_run_writes_results_metrics_and_figures(tmp_path, capsys):
    assert main(["run", S40K, "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "max |e_f|" in out and "4.1_ke40k" in out
    folder = tmp_path / "4.1_ke40k"
    cols = read_csv(folder / "result.csv")
    assert list(cols)[0] == "time" and REQUIRED_COLUMNS <= set(cols)
    assert len(cols["time"]) == 601
    metrics = json.loads((folder / "metrics.json").read_text())
    assert REQUIRED_METRICS <= set(metrics) and metrics["stable"] is True
    assert metrics["max_abs_ef"] == pytest.approx(0.092, abs=1e-3)
    for png in ("force.png", "position.png"):
        assert (folder / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "k_f = 30.0" in (folder / "scenario.toml").read_text()


def test_set_override_changes_the_run(tmp_path, capsys):
    assert main(["run", S40K, "--out", str(tmp_path), "--quiet", "--no-plots", "--set", "controller.k_f=20",
                 "--set", "name='kf20'"]) == 0
    m = json.loads((tmp_path / "kf20" / "metrics.json").read_text())
    assert "k_f = 20" in (tmp_path / "kf20" / "scenario.toml").read_text()
    assert m["max_abs_ef"] != pytest.approx(0.092, abs=1e-4)


def test_malformed_scenario_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(S40K).read_text().replace("k_f = 30.0", "k_f = -3.0"))
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.toml: controller.k_f:" in err[0]
    assert not (tmp_path / "out").exists()  # nothing run


def test_bad_set_exit_2(tmp_path, capsys):
    assert main(["run", S40K, "--out", str(tmp_path), "--set", "controller.bogus=1"]) == 2
    assert "controller.bogus" in capsys.readouterr().err


def test_missing_fmu_exit_2_names_path(tmp_path, capsys):
    assert main(["run", S40K, "--out", str(tmp_path), "--set", f"plant.fmu='{tmp_path}/missing.fmu'"]) == 2
    err = capsys.readouterr().err
    assert "missing.fmu: no such FMU file" in err and "Traceback" not in err


def test_divergence_exit_1_results_kept(tmp_path, capsys):
    rc = main(["run", S40K, "--out", str(tmp_path), "--quiet", "--set", "controller.K=[4200, 500]",
               "--set", "controller.K3=[7000, 3000]"])
    assert rc == 1
    out = capsys.readouterr().out
    assert "stable" in out and "NO at t =" in out
    folder = tmp_path / "4.1_ke40k"
    m = json.loads((folder / "metrics.json").read_text())
    assert m["stable"] is False and m["t_fail"] <= 0.005 and m["reason"]
    assert len(read_csv(folder / "result.csv")["time"]) == m["steps"] + 1
    assert (folder / "force.png").exists()


def test_every_file_checked_before_anything_runs(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(S40K).read_text().replace('variant = "constant_stiffness"', 'variant = "bogus"'))
    assert main(["run", S40K, str(bad), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "bad.toml: controller.variant" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_progress_eta_before_the_first_step_is_not_nan():
    import io
    from fatcosim.cli import ProgressPrinter

    buf = io.StringIO()
    p = ProgressPrinter("x", stream=buf)
    p(0, 600)
    assert "nan" not in buf.getvalue() and "time left unknown" in buf.getvalue()
    assert p.eta(0, 600) == "time left unknown" and p.eta(600, 600) == "done"
    t_first, _ = p._origin
    p._origin = (t_first - 2.0, 0)  # 2 s for 150 of 600 steps -> 6 s left
    assert p.eta(150, 600) == "~  6.0 s left"


def test_progress_eta_leaves_the_start_up_out():
    """Issue 23: a 0.75 s run printed "~6.1 s left" because the start-up counted as running. The
    rate is taken from the first report on: 5 s of start-up before it, then 1 s for 100 steps."""
    import io
    from fatcosim.cli import ProgressPrinter

    p = ProgressPrinter("x", stream=io.StringIO())
    p.t0 -= 5.0  # constructed 5 s before the first step report
    p(100, 400)  # the first report: after the start-up
    t_first, n_first = p._origin
    p._origin = (t_first - 1.0, n_first - 100)  # 1 s for the 100 steps before it
    assert p.eta(100, 400) == "~  3.0 s left"   # 300 steps at 100 per s, not 6 s per 100
    assert ProgressPrinter("y", stream=io.StringIO()).eta(5, 10) == "time left unknown"


def test_progress_on_a_terminal_clears_the_line_and_is_plain_on_a_pipe():
    import io
    from fatcosim.cli import ProgressPrinter

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    p = ProgressPrinter("x", stream=tty)
    for n in (100, 200, 600):
        p(n, 600)
    # each rewrite starts at the line's beginning and erases what a longer earlier line left
    parts = tty.getvalue().split("\r")[1:]
    assert len(parts) == 3 and all(part.rstrip("\n").endswith(ProgressPrinter.CLEAR_TO_END) for part in parts)
    assert parts[-1].endswith("done" + ProgressPrinter.CLEAR_TO_END + "\n")
    pipe = io.StringIO()
    q = ProgressPrinter("x", stream=pipe)
    for n in range(0, 601, 50):
        q(n, 600)
    text = pipe.getvalue()
    assert "\r" not in text and "\x1b" not in text
    assert len(text.splitlines()) == 5  # 0, 25, 50, 75 and 100 %


def test_quiet_keeps_one_line_per_scenario_and_no_table(tmp_path, capsys):
    assert main(["run", S40K, "--out", str(tmp_path), "--quiet", "--no-plots"]) == 0
    cap = capsys.readouterr()
    lines = cap.out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("4.1_ke40k: max |e_f| = 0.0920 N, RMS e_f = 0.0591 N")
    assert str(tmp_path / "4.1_ke40k") in lines[0]
    assert "wall time" not in cap.out and cap.err == ""


def test_units_of_every_column_and_metric(tmp_path, capsys):
    from fmpy.util import read_csv as fmpy_read_csv

    assert main(["run", S40K, "--out", str(tmp_path), "--quiet", "--no-plots"]) == 0
    folder = tmp_path / "4.1_ke40k"
    units = json.loads((folder / "result.csv.units.json").read_text())
    cols = read_csv(folder / "result.csv")
    assert units["file"] == "result.csv" and list(units["units"]) == list(cols)
    assert all(units["units"][n] for n in cols)
    assert (units["units"]["time"], units["units"]["f_e"], units["units"]["k_e"], units["units"]["tau1"]) \
        == ("s", "N", "N/m", "N.m")
    # the CSV itself stays plain: fmpy reads it with the same names and values
    rec = fmpy_read_csv(str(folder / "result.csv"))
    assert list(rec.dtype.names) == list(cols)
    np.testing.assert_array_equal(rec["f_e"], cols["f_e"])
    m = json.loads((folder / "metrics.json").read_text())
    assert m["units"]["max_abs_ef"] == "N" and m["units"]["max_abs_ey"] == "m" and m["units"]["t_eval"] == "s"
    numbers = {k for k, v in m.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    assert numbers <= set(m["units"])


def test_run_help_states_the_metric_grid(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "control samples t_n = t0 + n*run.step" in out
    assert "a peak between two control samples is not seen" in out
    assert "--quiet" in out and "no summary table" in out


def test_every_commands_help_is_wrapped(capsys):
    """Issue 23: seven commands printed their description as one line of 500+ characters. Every
    help text's prose now fits HELP_WIDTH; only command examples may be longer."""
    import re
    from fatcosim.cli import HELP_WIDTH, build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    commands = [[]] + [[name] for name in sub.choices]
    commands += [["scenarios", "list"], ["scenarios", "copy"]]
    for argv in commands:
        with pytest.raises(SystemExit):
            main(argv + ["--help"])
        out = capsys.readouterr().out
        long = [line for line in out.splitlines()
                if len(line) > HELP_WIDTH and not re.match(r"\s+(nice )?fatcosim ", line)]
        assert long == [], (argv, long)
