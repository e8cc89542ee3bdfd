"""Bad input of every kind the binding takes: each is a Python exception that says what is
wrong, never a crash, a hang or a silently wrong number."""

import math
import os

import phs
import pytest


@pytest.fixture(scope="module")
def msd():
    from conftest import MODELS

    return phs.Model.from_file(MODELS / "mass_spring_damper.toml")


CASES = [
    ("set NaN", lambda m: m.set("k", float("nan")), ValueError, "not a finite number"),
    ("t_end ∞", lambda m: m.simulate(t_end=math.inf), ValueError, "t_end=inf: must be finite"),
    ("dt NaN", lambda m: m.simulate(dt=float("nan")), ValueError, "dt=NaN: must be finite and > 0"),
    ("columns of ints", lambda m: m.simulate(columns=[1, 2]), TypeError, "must be a list of column names"),
    ("a string for columns", lambda m: m.simulate(columns="t"), TypeError, "must be a list of column names"),
    ("negative iterations", lambda m: m.simulate(max_iterations=-1), ValueError, "max_iterations=-1: must be at"),
    ("zero decimation", lambda m: m.simulate(decimation=0), ValueError, "decimation=0: must be at least 1"),
    ("negative decimation", lambda m: m.simulate(decimation=-3), ValueError, "decimation=-3: must be at least 1"),
    ("a float decimation", lambda m: m.simulate(decimation=2.5), TypeError, "a whole number"),
    ("negative jobs", lambda m: phs.sweep(m, {"k": [1.0]}, jobs=-1), ValueError, r"jobs=-1: must be ≥ 0"),
    ("metrics of ints", lambda m: phs.sweep(m, {"k": [1.0]}, metrics=[1]), TypeError, "'column:how' strings"),
    ("a rate when continuous", lambda m: m.simulate(mode="continuous", rate=100.0), ValueError, "applies to"),
    ("an unknown mode", lambda m: m.simulate(mode="fast"), ValueError, "expected one of: continuous, sampled"),
    ("10²¹ steps", lambda m: m.simulate(t_end=1e12, dt=1e-9), ValueError, r"more than 2\^53"),
    ("a NaN in a grid", lambda m: phs.sweep(m, {"k": [float("nan")]}), ValueError, "is not finite"),
    ("a string grid", lambda m: phs.sweep(m, {"k": "abc"}), TypeError, "must be a list"),
    ("10⁷ runs and more", lambda m: phs.sweep(m, {"k": list(range(4000)), "b": list(range(4000))}), ValueError,
     "more than 10000000 runs"),
    ("an unknown port", lambda m: m.simulate(watch_ports=["nope"]), ValueError, "no input 'nope'"),
    ("a tolerance of 2", lambda m: m.simulate(t_end=0.01).audit(tolerance=2.0), ValueError, r"\[1e-16, 1\)"),
    ("a state of the wrong length", lambda m: m.check().hamiltonian([1.0]), ValueError, "the system has 2 states"),
    ("binary text", lambda m: phs.Model.from_str("\x00\x01[[["), phs.ModelError, "TOML syntax"),
    ("a bool for t_end", lambda m: m.simulate(t_end=True), TypeError, "t_end=True: must be a number of seconds, not a bool"),
    ("a bool parameter", lambda m: m.parameter("k", True), TypeError, r"parameter\(\"k\", True\): the value must be"),
    ("a NaN parameter", lambda m: m.parameter("k", float("nan")), ValueError, "not a finite number"),
    ("a grid of bools", lambda m: phs.sweep(m, {"k": [True, False]}), TypeError, "must be a list"),
    ("ports as a string", lambda m: m.simulate(t_end=0.01).audit(ports="force.e"), TypeError,
     r"ports='force.e': a list of names, not a string \(ports=\['force.e'\]\)"),
    ("a state as a string", lambda m: m.check().hamiltonian("ab"), TypeError, "x='ab': must be a list"),
    ("a column twice", lambda m: m.simulate(columns=["mass.p", "mass.p"]), ValueError, '"mass.p" is given twice'),
    ("iterations past 2⁶³", lambda m: m.simulate(max_iterations=10**20), ValueError, "out of range"),
    ("a string tolerance", lambda m: m.simulate(t_end=0.01).audit(tolerance="x"), TypeError,
     r"tolerance='x': must be a number in \[1e-16, 1\)"),
    ("a float for jobs", lambda m: phs.sweep(m, {"k": [1.0]}, jobs=1.5), TypeError,
     "jobs=1.5: must be a whole number of threads"),
    ("a list that holds itself", lambda m: phs.Model("x").element("f", "se", value=(lambda l: (l.append(l), l)[1])([])),
     ValueError, "nested more than 32 deep"),
    ("a model as its own part", lambda m: (lambda x: x.subsystem("p", x))(phs.Model("x")), ValueError,
     "cannot be a part of itself"),
    ("a field that is an object", lambda m: phs.Model().element("a", "spring", stiffness={"x": object()}),
     TypeError, "field 'stiffness.x'"),
    ("an unbonded port", lambda m: phs.Model("é").add_spring("ß", stiffness=1.0).check(), phs.ModelError,
     "port 0 of 'ß' is not connected"),
]


@pytest.mark.parametrize("name,call,error,message", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_an_exception_that_says_what(msd, name, call, error, message):
    with pytest.raises(error, match=message):
        call(msd)


def test_a_directory_and_a_fifo_are_not_model_files(tmp_path):
    with pytest.raises(phs.ModelError, match="is a directory"):
        phs.Model.from_file(tmp_path)
    fifo = tmp_path / "model.toml"
    os.mkfifo(fifo)  # a reader that opened it would wait for a writer forever
    with pytest.raises(phs.ModelError, match="not a regular file|FIFO|fifo"):
        phs.Model.from_file(fifo)


def test_values_set_are_written_back(msd):
    m = phs.Model.from_str(msd.to_toml())
    m.set("spring.stiffness", 70.0)
    back = phs.Model.from_str(m.to_toml())
    assert back.check().Q[1][1] == m.check().Q[1][1] == 70.0


def test_a_failed_run_of_a_sweep_is_neither_balanced_nor_passive():
    # Newton cannot converge in one iteration on the stiff spring: the second run fails at once
    m = (phs.Model("hs").add_one_junction("v").add_mass("m", mass=1.0, initial=100.0)
         .add_hardening_spring("s", stiffness=1.0, hardening=1e6).bond("v", "m").bond("v", "s"))
    table = phs.sweep(m, {"s.hardening": [0.0, 1e6]}, t_end=1.0, dt=0.1, max_iterations=1)
    assert table["status"][0] == "ok" and table["passive"][0] and table["balanced"][0]
    assert table["status"][1].startswith("failed")
    assert not table["passive"][1] and not table["balanced"][1]
    with pytest.raises(phs.SimulationError) as e:
        m.simulate(t_end=1.0, dt=0.1, max_iterations=1)
    assert table["steps"][1] == e.value.run.steps == 0
