"""A bad plant loses only its own run: fault-injection plants in `fatcosim run`, the engine and a report.

The plants of tests/fault_plants.py misbehave from t = 0.3 s of the 0.6 s scenario 4.1_ke40k
(1 ms steps). The child publishes every recorded row in a shared ring as it is made
(engine.ring), so a plant that dies or hangs in its step from t = 0.3 s leaves every sample
up to 0.3 s (301), as one that returns an error or NaN (seen by the master itself) does.
"""
import json
import os
import re
import shutil
import zipfile
from pathlib import Path

import psutil
import pytest

from fatcosim.cli import main
from fatcosim.engine.outdir import OutputLock
from fatcosim.engine.results import read_csv
from fatcosim.engine.tasks import Engine, RunSpec
from fatcosim.scenario.schema import load_scenario
from fatcosim.studies.report import generate_report
from fault_plants import FAULT_T

ROOT = Path(__file__).resolve().parents[1]
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
S10K = ROOT / "scenarios" / "paper" / "4.1_ke10k.toml"

#: Samples up to the fault's time, t = 0 .. FAULT_T (the step from FAULT_T is the one lost)
KEPT = round(FAULT_T / 1e-3) + 1

#: kind -> (status, reason pattern, samples kept)
EXPECTED = {
    "segv": ("crashed", r"plant process killed by SIGSEGV", KEPT),
    "exit": ("crashed", r"plant process exited with status 3", KEPT),
    "hang": ("timeout", r"run\.timeout = 2 s of wall-clock time exceeded; the plant process was killed", KEPT),
    "error": ("failed", r"plant failed: .*fmi2DoStep returned Error \(fmi2DoStep: injected fault at t = 0\.3\)",
              KEPT),
    "nan": ("diverged", r"non-finite plant output f_e", KEPT),
}


def _children() -> list:
    me = psutil.Process()
    return [p for p in me.children(recursive=True)
            if p.name() == "fatcosim-plant" or "fatcosim.engine.child" in " ".join(p.cmdline())]


def _fault_file(tmp_path, kind, fmu) -> Path:
    text = S40K.read_text()
    text = re.sub(r'(?m)^name = .*$', f'name = "fault_{kind}"', text)
    text = text.replace("[run]", f"[run]\ntimeout = 2.0", 1)
    text = text.replace("[plant]", f"[plant]\nfmu = '{fmu}'", 1) if "[plant]" in text else \
        text + f"\n[plant]\nfmu = '{fmu}'\n"
    f = tmp_path / f"fault_{kind}.toml"
    f.write_text(text)
    load_scenario(f)  # a valid file
    return f


@pytest.fixture(scope="module")
def healthy(plant_fmu):
    """The healthy run's metrics, in this process (the reference for the isolated ones)."""
    from fatcosim.engine.master import run_scenario
    return run_scenario(load_scenario(S40K), fmu=plant_fmu).metrics


def test_run_a_crash_c_every_fault_costs_only_its_run(tmp_path, fault_fmus, plant_fmu, healthy, capsys):
    files = [_fault_file(tmp_path, k, fault_fmus[k]) for k in EXPECTED]
    out = tmp_path / "out"
    # the fault files name their plant; the healthy ones use the default FMU (built from plant_src/)
    argv = ["run", str(S40K), *map(str, files), str(S10K), "--out", str(out), "--quiet", "--no-plots"]
    assert main(argv) == 1
    printed = capsys.readouterr().out
    for kind, (status, reason, n) in EXPECTED.items():
        folder = out / f"fault_{kind}"
        m = json.loads((folder / "metrics.json").read_text())
        assert m["status"] == status, (kind, m["reason"])
        assert re.search(reason, m["reason"]), (kind, m["reason"])
        cols = read_csv(folder / "result.csv")
        assert len(cols["time"]) == n == m["steps"] + 1, kind
        assert m["t_reached"] == pytest.approx(cols["time"][-1]) and cols["time"][-1] <= FAULT_T + 1e-9
        # the incremental figures of what arrived: the healthy run's over the same samples
        assert m["t_contact"] == healthy["t_contact"]
        assert f"fault_{kind}: {status}, stable NO at t = " in printed  # the --quiet line
    for name in ("4.1_ke40k", "4.1_ke10k"):  # before and after the faults: complete
        m = json.loads((out / name / "metrics.json").read_text())
        assert m["status"] == "complete" and m["stable"] is True
    m40 = json.loads((out / "4.1_ke40k" / "metrics.json").read_text())
    assert m40["max_abs_ef"] == healthy["max_abs_ef"] and m40["rms_ef"] == pytest.approx(healthy["rms_ef"], rel=1e-13)
    assert not [p for p in out.iterdir() if ".part-" in p.name]
    assert not _children()


def test_engine_inline_outcomes_and_child_reuse(fault_fmus, plant_fmu, healthy):
    specs = [RunSpec(load_scenario(S40K, [f"plant.fmu='{plant_fmu}'"]), "ok1"),
             RunSpec(load_scenario(S40K, [f"plant.fmu='{fault_fmus['segv']}'"]), "segv", keep_samples=False),
             RunSpec(load_scenario(S40K, [f"plant.fmu='{plant_fmu}'", "controller.k_f=20"]), "ok2"),
             RunSpec(load_scenario(S40K, [f"plant.fmu='{plant_fmu}'"]), "ok3")]
    with Engine(scheduler="inline") as engine:
        out = {o.label: o for o in engine.run_many(specs)}
        assert engine.info["engine"] == "inline"
    assert out["segv"].status == "crashed" and out["segv"].columns is None
    for k in ("ok1", "ok2", "ok3"):
        assert out[k].status == "complete" and len(out[k].columns["time"]) == 601
    # the reused, reset FMU gives the same run as a fresh one, bit for bit
    assert out["ok1"].metrics["max_abs_ef"] == out["ok3"].metrics["max_abs_ef"] == healthy["max_abs_ef"]
    assert out["ok2"].metrics["max_abs_ef"] != healthy["max_abs_ef"]
    assert not _children()


def test_report_mixing_faulty_and_healthy_plants(tmp_path, fault_fmus, plant_fmu, healthy, capsys):
    files = [_fault_file(tmp_path, k, fault_fmus[k]) for k in EXPECTED] + [S40K, S10K]
    out = tmp_path / "rep"
    status = generate_report(files, out, jobs=2, fmu=plant_fmu)
    assert status.complete and status.finished == 7 and status.failed == len(EXPECTED)
    err = capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"]["engine"] == "dask" and summary["engine"]["workers"] == 2
    assert summary["interrupted"] is False and summary["finished"] == summary["planned"] == 7
    scen = summary["scenarios"]
    for kind, (st, reason, n) in EXPECTED.items():
        e = scen[f"fault_{kind}"]
        assert e["status"] == st and re.search(reason, e["reason"]), (kind, e["reason"])
        assert e["verdict"].startswith("diverged at t = " if st == "diverged" else f"{st} at t = "), e["verdict"]
        assert len(read_csv(out / "runs" / f"fault_{kind}" / "result.csv")["time"]) == n
    assert summary["statuses"] == {"crashed": 2, "timeout": 1, "failed": 1, "diverged": 1, "complete": 2}
    assert scen["4.1_ke40k"]["status"] == "complete"
    assert scen["4.1_ke40k"]["metrics"]["max_abs_ef"] == healthy["max_abs_ef"]
    md = (out / "report.md").read_text()
    assert "**Runs that did not end normally:**" in md and "`fault_segv` (crashed)" in md
    assert "Ran on: a local Dask cluster" in md
    for kind in EXPECTED:
        assert f"[{len(EXPECTED) + 2}/7]" in err or "/7]" in err
    # every run folder is complete (metrics.json) and nothing temporary is left
    for name in scen:
        assert (out / "runs" / name / "metrics.json").is_file()
    assert not [p for p in tmp_path.rglob("*") if ".part-" in p.name]


def test_second_writer_on_the_same_out_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    with OutputLock(out / ".fatcosim.lock", str(out)):
        assert main(["run", str(S40K), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another fatcosim (pid " in err[0] and str(out) in err[0]
    assert not (out / "4.1_ke40k").exists()
    with OutputLock(tmp_path / ".rep.lock", "rep"):
        assert main(["report", str(S40K), "--out", str(tmp_path / "rep")]) == 2
    assert "another fatcosim" in capsys.readouterr().err


@pytest.mark.parametrize("command", [
    ["sweep", str(S40K), "--grid", "controller.k_f=1,2"],
    ["tune", str(S40K), "--param", "controller.k_f=0.5:2", "--param", "controller.adaptation.Q1=0.5:500:log", "--budget", "4"],
    ["baselines", "--only", "delay"],
])
def test_second_writer_of_a_study_folder_is_refused(tmp_path, capsys, command):
    """sweep, tune and baselines take the same lock as a report (``.NAME.lock`` beside the
    folder): while another fatcosim holds it, nothing runs, the folder is untouched, exit 2."""
    out = tmp_path / "study"
    out.mkdir()
    (out / "mine.txt").write_text("a user's file\n")
    with OutputLock(tmp_path / ".study.lock", str(out)):
        assert main([*command, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another fatcosim (pid " in err[-1] and str(out) in err[-1], err
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]


def test_duplicate_names_refused_before_anything_runs(tmp_path, capsys):
    copy = tmp_path / "copy.toml"
    copy.write_text(S40K.read_text())
    assert main(["run", str(S40K), str(copy), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "names must differ" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("case", ["file", "unwritable", "long_name"])
def test_bad_output_location_found_before_the_run(tmp_path, case, capsys):
    argv = ["run", str(S40K), "--quiet"]
    if case == "file":
        (tmp_path / "f").write_text("x")
        argv += ["--out", str(tmp_path / "f")]
        want = "exists and is not a folder"
    elif case == "unwritable":
        argv += ["--out", "/proc/fatcosim-out"]  # not creatable, even as root
        want = "cannot create the output folder"
    else:
        argv += ["--out", str(tmp_path / "o"), "--set", f"name='{'n' * 300}'"]
        want = "bytes long"
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and want in err[0], err


def test_reused_folder_replaced_whole(tmp_path, capsys):
    """A run folder fatcosim wrote (its marker lists every file) is replaced whole: the figures of
    the earlier run, with plots, do not survive a run without them."""
    out = tmp_path / "out"
    assert main(["run", str(S40K), "--out", str(out), "--quiet", "--set", "run.stop_time=0.05"]) == 0
    assert (out / "4.1_ke40k" / "force.png").is_file()
    assert main(["run", str(S40K), "--out", str(out), "--quiet", "--no-plots",
                 "--set", "run.stop_time=0.1"]) == 0
    files = sorted(p.name for p in (out / "4.1_ke40k").iterdir())
    assert files == [".fatcosim-owner.json", "metrics.json", "result.csv", "result.csv.units.json", "scenario.toml"]
    assert json.loads((out / "4.1_ke40k" / "metrics.json").read_text())["planned_steps"] == 100


def test_fmu_without_a_binary_for_this_platform_is_one_line_exit_2(tmp_path, plant_fmu, capsys):
    bad = tmp_path / "nobinary.fmu"
    with zipfile.ZipFile(plant_fmu) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
            else:
                dst.writestr(item.filename.replace("linux64", "darwin64"), src.read(item))
    assert main(["run", str(S40K), "--out", str(tmp_path / "o"), "--set", f"plant.fmu='{bad}'"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no usable binary for this platform" in err[0] and "darwin64" in err[0], err
    assert "Traceback" not in err[0] and not (tmp_path / "o").exists()


def test_memory_exhaustion_costs_only_its_run(tmp_path, fault_fmus, monkeypatch, capsys):
    """A plant that eats memory hits the child's address-space limit (here 600 MB) and dies there."""
    monkeypatch.setenv("FATCOSIM_CHILD_MEMORY_MB", "600")
    f = _fault_file(tmp_path, "oom", fault_fmus["oom"])
    # filling 600 MB takes seconds on a loaded machine: this test is about the limit, not the clock
    f.write_text(f.read_text().replace("timeout = 2.0", "timeout = 30.0", 1))
    out = tmp_path / "out"
    assert main(["run", str(f), str(S10K), "--out", str(out), "--quiet", "--no-plots"]) == 1
    m = json.loads((out / "fault_oom" / "metrics.json").read_text())
    assert m["status"] == "crashed" and "SIGABRT" in m["reason"], m["reason"]
    assert m["steps"] + 1 == KEPT
    assert json.loads((out / "4.1_ke10k" / "metrics.json").read_text())["status"] == "complete"


@pytest.mark.parametrize("kind", ["fmi3", "pythonfmu"])
def test_a_reused_plant_gives_the_fresh_plants_run(kind, tmp_path):
    """The child resets and reuses its plant between runs (fmi2Reset / fmi3Reset; a plant whose
    reset fails gets a fresh instance): the same figures as a fresh instance in this process,
    bit for bit, also after a run with other gains."""
    from fatcosim.engine.master import run_scenario
    from fatcosim.plant.build import build_fmu3

    if kind == "fmi3":
        fmu = build_fmu3(tmp_path / "FingerPlant3.fmu", force=True)
        scen = S40K
    else:
        pytest.importorskip("pythonfmu")
        import pythonfmu_plant
        fmu = pythonfmu_plant.build(pythonfmu_plant.FINGER_SCRIPT, tmp_path)
        scen = ROOT / "scenarios" / "examples" / "4.1_ke40k_pythonfmu.toml"
    sets = [f"plant.fmu='{fmu}'", "run.stop_time=0.3"]
    fresh = run_scenario(load_scenario(scen, sets)).metrics
    specs = [RunSpec(load_scenario(scen, sets), "a"), RunSpec(load_scenario(scen, sets + ["controller.k_f=20"]), "kf20"),
             RunSpec(load_scenario(scen, sets), "b")]
    with Engine(scheduler="inline") as engine:
        out = {o.label: o for o in engine.run_many(specs)}
    for k in ("a", "b"):
        assert out[k].status == "complete"
        for key in ("max_abs_ef", "rms_ef", "max_abs_ey", "t_contact"):
            assert out[k].metrics[key] == pytest.approx(fresh[key], rel=1e-13), (k, key)
    assert out["kf20"].metrics["max_abs_ef"] != fresh["max_abs_ef"]


def test_a_file_in_the_way_is_never_replaced(tmp_path, capsys):
    """Only folders are replaced whole: a file (or a link) where the output would go is an error."""
    precious = tmp_path / "precious"
    precious.write_text("keep me")
    assert main(["report", str(S40K), "--out", str(precious)]) == 2
    out = tmp_path / "out"
    out.mkdir()
    (out / "4.1_ke40k").write_text("keep me too")
    (out / "linked").symlink_to(tmp_path)
    assert main(["run", str(S40K), "--out", str(out), "--quiet"]) == 2
    text = S40K.read_text().replace('name = "4.1_ke40k"', 'name = "linked"')
    (tmp_path / "linked.toml").write_text(text)
    assert main(["run", str(tmp_path / "linked.toml"), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all("exists and is not a folder" in e for e in err), err
    assert precious.read_text() == "keep me" and (out / "4.1_ke40k").read_text() == "keep me too"
    assert (out / "linked").is_symlink() and precious.exists()
    # a folder of someone else's files is not replaced either
    (out / "4.1_ke40k").unlink()
    (out / "4.1_ke40k").mkdir()
    (out / "4.1_ke40k" / "notes.txt").write_text("mine")
    assert main(["run", str(S40K), "--out", str(out), "--quiet"]) == 2
    assert "not a folder fatcosim wrote" in capsys.readouterr().err
    assert (out / "4.1_ke40k" / "notes.txt").read_text() == "mine"


def test_reused_plant_with_table_files_jumps_and_chirps():
    """Runs that send the plant a table file (scanned wall), a stiffness jump and a chirp, in one
    child one after the other: each gives the fresh in-process run's figures, to the bit."""
    from fatcosim.engine.master import run_scenario

    ex = ROOT / "scenarios" / "examples"
    files = [ex / "scanned_wall.toml", ex / "ke_drop_0.3s.toml", ex / "fd_chirp.toml", ex / "scanned_wall.toml"]
    fresh = [run_scenario(load_scenario(f)).metrics for f in files]
    with Engine(scheduler="inline") as engine:
        out = list(engine.run_many([RunSpec(load_scenario(f), str(i), keep_samples=False)
                                    for i, f in enumerate(files)]))
    for f, o in zip(fresh, out):
        assert o.status == "complete"
        assert (o.metrics["max_abs_ef"], o.metrics["t_contact"]) == (f["max_abs_ef"], f["t_contact"])


@pytest.fixture(scope="module")
def early_faults(tmp_path_factory) -> dict:
    """The segv, exit and hang plants misbehaving from t = 0.25 s (the issue's reproduction)."""
    from fault_plants import build_fault_fmu

    out = tmp_path_factory.mktemp("early_faults")
    return {kind: build_fault_fmu(kind, out, at=0.25) for kind in ("segv", "exit", "hang")}


def test_a_fault_at_0_25_s_keeps_every_sample_before_it(tmp_path, early_faults, healthy, capsys):
    """A crash, an exit or a hang in the step from t = 0.25 s loses only that step: the 251
    samples t = 0 .. 0.25 s are in result.csv (main kept 0 of them: chunks of 256), equal to
    the healthy run's."""
    from fatcosim.engine.master import run_scenario

    files = [_fault_file(tmp_path, k, early_faults[k]) for k in early_faults]
    out = tmp_path / "out"
    assert main(["run", *map(str, files), "--out", str(out), "--quiet", "--no-plots"]) == 1
    capsys.readouterr()
    ref = run_scenario(load_scenario(S40K, ["run.stop_time=0.25"])).columns
    for kind in early_faults:
        m = json.loads((out / f"fault_{kind}" / "metrics.json").read_text())
        assert m["status"] == EXPECTED[kind][0], (kind, m["reason"])
        cols = read_csv(out / f"fault_{kind}" / "result.csv")
        assert len(cols["time"]) == 251 == m["steps"] + 1, kind
        assert cols["time"][-1] == pytest.approx(0.25)
        for name in ("time", "f_e", "tau1", "omega_sum"):  # the rows as recorded (CSV's 10 digits)
            assert cols[name] == pytest.approx(ref[name], rel=1e-9, abs=1e-12), (kind, name)
    assert not _children()


def test_a_slow_plants_rows_reach_disk_as_they_come(tmp_path):
    """A plant of 0.5 s a step: each row is in result.csv within 0.1 s of the end of the step
    that made it (main wrote nothing before the end of the run). The plant stamps the
    wall-clock time each step ends; this test polls the CSV every 5 ms."""
    import subprocess
    import sys
    import time

    from fault_plants import build_fault_fmu

    fmu = build_fault_fmu("crawl", tmp_path / "fmus", at=0.0)
    stamps = tmp_path / "stamps.txt"
    out = tmp_path / "out"
    env = dict(os.environ, FATCOSIM_TEST_STAMPS=str(stamps))
    p = subprocess.Popen([sys.executable, "-m", "fatcosim.cli", "run", str(S40K), "--out", str(out), "--quiet",
                          "--no-plots", "--set", f"plant.fmu='{fmu}'", "--set", "run.stop_time=0.008"],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    seen: dict[int, float] = {}  # rows on disk -> wall-clock time first seen
    try:
        while p.poll() is None:
            for f in out.glob(".*.part-*/result.csv"):
                rows = f.read_bytes().count(b"\n") - 1
                if rows > 0 and rows not in seen:
                    seen[rows] = time.time()
            time.sleep(0.005)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.wait() == 0, p.stderr.read()
    ended = [float(x) for x in stamps.read_text().split()]
    assert len(ended) == 8  # steps 0 -> 1 .. 7 -> 8
    # row k + 1 (t = (k + 1) ms) is made when step k has ended; it is on disk 0.1 s later at most
    lags = [seen[k + 2] - ended[k] for k in range(7) if k + 2 in seen]
    assert len(lags) == 7, sorted(seen)  # each row came on its own, before the next step ended
    assert max(lags) <= 0.1, lags
