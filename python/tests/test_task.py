"""Tasks (issue 24, part 1): check validates a [task] table, run refuses it with the CLI's error."""

import pytest

import codesign

TASK = {
    "plant": {"kind": "urdf", "file": "tests/fixtures/urdf/pendulum.urdf"},
    "controller": {"kind": "pd", "kp": 300.0, "kd": 11.0, "feedforward": "inverse_dynamics"},
    "simulation": {"horizon": 2.0, "dt": 0.01},
    "task": {"reference": {"pivot": "0.3*sin(2*pi*1.2*t)"}},
}


def test_check_accepts_a_task_and_run_refuses_it(root, monkeypatch):
    monkeypatch.chdir(root)
    summary = codesign.check(TASK)
    assert summary["plant"] == "urdf"
    with pytest.raises(codesign.ProblemError) as e:
        codesign.run(TASK)
    assert e.value.key == "task"
    assert "tasks are not simulated yet" in e.value.message


def test_a_bad_reference_names_the_key(root, monkeypatch):
    monkeypatch.chdir(root)
    bad = dict(TASK, task={"reference": {"knee": "0.1*t"}})
    with pytest.raises(codesign.ProblemError) as e:
        codesign.check(bad)
    assert e.value.key == "task.reference.knee"
    assert 'unknown joint "knee"' in e.value.message
