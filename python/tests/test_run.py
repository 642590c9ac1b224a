"""codesign.run: equal to `codesign run --json`, GIL released, interruptible, jobs-invariant."""

import _thread
import json
import threading
import time

import pytest

import codesign
from conftest import without

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

PAPER = "problems/paper-simulation.toml"
# Noisy trials (20 per disturbance): the one to check that jobs do not change results.
NOISY = "problems/paper-scenario2.toml"
# The longest of the checked-in problems (about 2 s on 2 cores): for the GIL and Ctrl-C.
LONG = "problems/paper-scenario1.toml"


def test_run_equals_the_cli_json_apart_from_timing(cli_json):
    got = codesign.run(PAPER)
    want = cli_json("run", PAPER, "--no-write")
    assert isinstance(got, dict) and isinstance(got, codesign.RunResult)
    assert set(got) == set(want) == {"problem", "controller", "studies", "timing"}
    assert without(got, "timing") == without(want, "timing")
    assert got["studies"][0]["optimum"]["value"] == want["studies"][0]["optimum"]["value"]


@pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11")
def test_a_dict_problem_gives_the_same_result_as_its_file(root):
    with open(root / PAPER, "rb") as f:
        spec = tomllib.load(f)
    assert without(codesign.run(spec), "timing") == without(codesign.run(PAPER), "timing")


def test_out_writes_the_report_folder(tmp_path, cli):
    got = codesign.run(PAPER, out=tmp_path / "report")
    written = json.loads((tmp_path / "report" / "result.json").read_text())
    assert without(written, "timing") == without(got, "timing")
    assert (tmp_path / "report" / "report.md").is_file()
    assert (tmp_path / "report" / "sweep.csv").read_text() == got.sweep_csv
    cli("run", PAPER, "--out", tmp_path / "cli", "--quiet")
    assert (tmp_path / "cli" / "sweep.csv").read_text() == got.sweep_csv


def test_results_do_not_depend_on_jobs():
    one = codesign.run(NOISY, jobs=1)
    two = codesign.run(NOISY, jobs=2)
    three = codesign.run(NOISY, jobs=3)
    assert without(one, "timing") == without(two, "timing") == without(three, "timing")
    assert one.trials_csv == two.trials_csv == three.trials_csv


def test_jobs_must_be_positive():
    with pytest.raises(ValueError, match="jobs: expected a positive number of threads"):
        codesign.run(PAPER, jobs=0)


def test_the_gil_is_released_while_it_runs():
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=tick)
    th.start()
    try:
        time.sleep(0.05)
        t0 = time.perf_counter()
        codesign.run(LONG, jobs=2)
        t1 = time.perf_counter()
    finally:
        stop.set()
        th.join()
    during = [t for t in ticks if t0 < t < t1]
    # With the GIL held for the whole run the thread could not tick at all in between; free, it
    # ticks about once a millisecond (fewer on a busy machine).
    assert t1 - t0 > 0.2, "the run was too short to tell"
    assert len(during) >= 20, (len(during), t1 - t0)


def test_ctrl_c_interrupts_it_at_once_and_writes_nothing(tmp_path):
    t0 = time.perf_counter()
    codesign.run(LONG, jobs=2)
    full = time.perf_counter() - t0
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        codesign.run(LONG, jobs=2, out=tmp_path / "never")
    took = time.perf_counter() - t0
    timer.join()
    assert took < 0.2 + 0.5 and took < full, (took, full)
    assert not (tmp_path / "never").exists()
    # The interrupted run does not disturb the next one.
    assert without(codesign.run(PAPER), "timing")["problem"] == "paper-simulation"
