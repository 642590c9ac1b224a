"""Tasks (issue 24): check validates a [task] table, run simulates it; what is not simulated
(an infinite horizon along a task) is refused with the CLI's error."""

import pytest

import codesign

TASK = {
    "plant": {"kind": "urdf", "file": "tests/fixtures/urdf/pendulum.urdf"},
    "controller": {"kind": "pd", "kp": 300.0, "kd": 11.0, "feedforward": "inverse_dynamics"},
    "simulation": {"horizon": 2.0, "dt": 0.01},
    "task": {"reference": {"pivot": "0.3*sin(2*pi*1.2*t)"}},
}


def test_check_accepts_a_task_and_run_refuses_an_infinite_horizon_along_it(root, monkeypatch):
    monkeypatch.chdir(root)
    summary = codesign.check(TASK)
    assert summary["plant"] == "urdf"
    infinite = dict(TASK, cost={"horizon": "infinite"})
    with pytest.raises(codesign.ProblemError) as e:
        codesign.run(infinite)
    assert e.value.key == "cost.horizon"
    assert "not simulated along a task" in e.value.message


def test_a_bad_reference_names_the_key(root, monkeypatch):
    monkeypatch.chdir(root)
    bad = dict(TASK, task={"reference": {"knee": "0.1*t"}})
    with pytest.raises(codesign.ProblemError) as e:
        codesign.check(bad)
    assert e.value.key == "task.reference.knee"
    assert 'unknown joint "knee"' in e.value.message
