"""The tune reads and parses each scenario file once and builds every candidate from that data
(issue 24): the candidates' scenarios must equal a fresh ``load_scenario`` with the same overrides."""
from __future__ import annotations

import pytest

import fatcosim.scenario.reading as reading
from fatcosim.data import resolve_scenario_path
from fatcosim.scenario.schema import ScenarioError, load_scenario, scenario_to_dict
from fatcosim.studies import tune
from fatcosim.studies.members import parse_perturb


class _RecordingEngine:
    """Collects the specs of a batch and runs none of them."""

    def __init__(self) -> None:
        self.specs = []
        self.lost = None

    def run_many(self, specs, stop=None):
        self.specs.extend(specs)
        return iter(())


@pytest.fixture
def counted_reads(monkeypatch):
    calls = []
    real = reading.read_toml

    def counting(path, *args, **kwargs):
        calls.append(str(path))
        return real(path, *args, **kwargs)
    monkeypatch.setattr(reading, "read_toml", counting)
    return calls


def test_candidates_equal_a_fresh_load_and_each_file_is_read_once(counted_reads):
    files = ["4.1_ke10k", "4.1_ke40k"]
    base = ["run.stop_time=0.3"]
    scen = tune._load(files, base)
    perturbs = parse_perturb("sensor.delay_samples=0,2")
    plan = tune._plan(scen, perturbs)
    horizons = [None, 0.4]  # the second file continued to a hold horizon: one more override
    cands = [{"controller.k_f": 5.0}, {"controller.k_f": 37.5}, {"controller.k_f": 290.0}]
    src = tune._Sources(files)
    counted_reads.clear()
    engine = _RecordingEngine()
    tune._evaluate(engine, src, plan, horizons, base, cands, 1)
    # every file read once for all candidates and members
    assert sorted(counted_reads) == sorted(str(resolve_scenario_path(f)) for f in files)
    assert src.reads == len(files)
    assert len(engine.specs) == len(cands) * len(plan)
    by_label = {s.label: s.scenario for s in engine.specs}
    for j, c in enumerate(cands):
        sets = base + [f"controller.k_f={c['controller.k_f']!r}"]
        for i, name, p in plan:
            extra = []
            fresh = load_scenario(files[i], sets)
            if p is not None:
                extra.append(p.set_for(fresh))
            if horizons[i] is not None:
                extra.append(f"run.stop_time={horizons[i]!r}")
            want = load_scenario(files[i], sets + extra)
            got = by_label[f"{1 + j}/{name}"]
            assert scenario_to_dict(got) == scenario_to_dict(want)
            assert got.source == want.source
    # the candidates differ where their overrides do (the equality above is not vacuous)
    kf = {round(s.scenario.controller.k_f, 9) for s in engine.specs}
    assert kf == {5.0, 37.5, 290.0}


def test_a_refused_candidate_fails_with_the_loaders_message():
    src = tune._Sources(["4.1_ke10k"])
    with pytest.raises(ScenarioError) as fresh:
        load_scenario("4.1_ke10k", ["controller.k_f=-1"])
    with pytest.raises(ScenarioError) as cached:
        src.load(0, ["controller.k_f=-1"])
    assert str(cached.value) == str(fresh.value)
    # the file stays parsed: a later valid candidate needs no second read
    assert src.load(0, ["controller.k_f=2"]).controller.k_f == 2.0
    assert src.reads == 1


def test_a_missing_file_fails_every_load_with_the_same_message(tmp_path):
    missing = tmp_path / "gone.toml"
    src = tune._Sources([missing])
    with pytest.raises(ScenarioError) as fresh:
        load_scenario(missing)
    for _ in range(2):
        with pytest.raises(ScenarioError) as cached:
            src.load(0, [])
        assert str(cached.value) == str(fresh.value)
    assert src.reads == 1
