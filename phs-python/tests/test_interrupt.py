"""The interpreter is released during runs and sweeps, and Ctrl-C stops them with what they
computed (the signal is sent by this process to itself; the runs are long enough that it
always lands during them)."""

import os
import signal
import threading

import phs
import pytest


def ctrl_c_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_stops_a_run_and_keeps_its_rows(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    timer = ctrl_c_after(0.3)
    with pytest.raises(phs.Interrupted) as e:
        # 10⁸ steps: a minute at least; a row every 1000 steps
        model.simulate(t_end=1e5, dt=1e-3, decimation=1000, columns=["t", "mass.p"])
    timer.join()
    run = e.value.run
    assert isinstance(e.value, KeyboardInterrupt)
    assert 1 < run.rows < 10**5 and run.trace["t"].shape == (run.rows,)
    assert run.error.startswith("interrupted")
    run.assert_power_balance(1e-12)  # the books of the rows computed balance


def test_ctrl_c_stops_a_sweep_and_keeps_its_rows(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    timer = ctrl_c_after(0.3)
    with pytest.raises(phs.Interrupted) as e:
        phs.sweep(model, {"k": [1.0, 2.0, 3.0, 4.0]}, t_end=1e6, dt=1e-3)
    timer.join()
    rows = e.value.rows
    assert all(s.startswith("interrupted") for s in rows["status"])
    assert len(rows["index"]) >= 1


def test_python_runs_while_a_simulation_does(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    done = threading.Event()
    started = threading.Event()

    def long_run():
        started.set()
        model.simulate(t_end=200.0, dt=1e-4, columns=["t"])  # 2·10⁶ steps
        done.set()

    worker = threading.Thread(target=long_run)
    worker.start()
    started.wait()
    # pure-Python work that needs the interpreter: with it held by the run, this would wait
    # for the whole run; released, it finishes long before
    total = sum(i * i for i in range(200_000))
    finished_first = not done.is_set()
    worker.join()
    assert total > 0 and finished_first
