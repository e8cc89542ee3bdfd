"""phs.Controller: a part ticked from Python as the runtime's controller. On a mass stepped in
Python it is the coupled model sampled at the rate; faults are flags, not exceptions; bad
input raises before the tick, naming what is wrong."""

import threading

import numpy as np
import pytest

import phs
from conftest import MODELS

PART = MODELS / "parts" / "energy_tank_controller.toml"
COUPLED = MODELS / "tank_part_mass.toml"


def tank(rate, **kw):
    return phs.Model.from_file(PART).controller(rate, **kw)


def loop_on_a_mass(ctrl, x_d, ticks, mass=1.0):
    """The tank part on scenario A's 1 kg mass, stepped in Python by the discrete gradient (the
    midpoint for a mass: exact for a force held over the period): the momentum, the tank's
    level and the budget at each tick."""
    period = ctrl.period
    e = ctrl.outputs.index("plant.e")
    p = x = force = 0.0
    momenta, levels, budgets = [], [], []
    for k in range(ticks):
        if k > 0:
            p_next = p + period * force
            x += period * (p + p_next) / (2.0 * mass)
            p = p_next
        out = ctrl.tick({"plant.f": p / mass, "plant.f.integral": x, "x_d": x_d[k]})
        assert ctrl.faults == [], (k, ctrl.faults)
        # the plant is driven by minus the controller's effort (power into the controller)
        force = -out[e]
        momenta.append(p)
        levels.append(ctrl.storage_energy("tank"))
        budgets.append(ctrl.budget)
    return np.array(momenta), np.array(levels), budgets, p, x


@pytest.mark.parametrize("rate", [1000.0, 100.0])
def test_on_a_mass_it_is_the_coupled_model_sampled_at_the_rate(rate):
    ticks = int(3 * rate)  # three seconds
    coupled = phs.Model.from_file(COUPLED).set("ctrl.law_rate", rate)
    run = coupled.simulate(mode="sampled", rate=rate, dt=1.0 / rate, t_end=3.0)
    x_d = run.trace["reference.value"]
    ctrl = tank(rate)
    momenta, levels, budgets, p, x = loop_on_a_mass(ctrl, x_d, ticks)
    s = run.trace["ctrl.tank.s"][:ticks]
    assert np.max(np.abs(momenta - run.trace["mass.p"][:ticks])) < 1e-12
    assert np.max(np.abs(levels - 0.5 * s * s)) < 1e-12
    # the mass reached 1 m, and every joule it gained left the tank through the port
    assert abs(x - 1.0) < 1e-2, x
    last = budgets[-1]
    kinetic = 0.5 * p * p
    assert last["ticks"] == ticks and last["faults"] == []
    assert abs(kinetic + last["supplied"]) < 1e-12, (kinetic, last["supplied"])
    assert abs(last["stored"] - 6.0 - last["supplied"] + last["dissipated"]) < 1e-12, last
    # lossless: the tank lent the mass about a joule and has it back
    assert levels.min() < 5.0 and last["dissipated"] == 0.0
    assert abs(last["stored"] - 6.0) < 1e-12, last


def test_inputs_by_name_or_in_order_give_the_same_commands():
    a, b = tank(1000.0), tank(1000.0)
    assert a.inputs == ["plant.f", "plant.f.integral", "x_d"]
    assert a.outputs[0] == "plant.e" and "tank" in a.storages
    for k in range(50):
        v, x, x_d = 0.01 * k, 0.0005 * k * k, 0.1
        by_name = a.tick({"x_d": x_d, "plant.f": v, "plant.f.integral": x})
        in_order = b.tick(np.array([v, x, x_d]))
        assert by_name.tobytes() == in_order.tobytes(), k
    assert a.budget == b.budget
    # at rest, asked to go to 0.1 m: k_co · 0.1 = 10 N towards it (−10 N into the controller)
    c = tank(1000.0)
    assert c.tick([0.0, 0.0, 0.1])[0] == pytest.approx(-10.0, abs=1e-12)
    assert c.rate == 1000.0 and c.period == 1e-3
    assert c.storage_energy("tank") == pytest.approx(6.0)


def test_a_non_finite_measurement_gives_zero_commands_and_a_fault():
    ctrl = tank(1000.0)
    ctrl.tick([0.0, 0.0, 0.1])
    out = ctrl.tick([float("nan"), 0.0, 0.1])
    assert ctrl.faults == ["NON_FINITE_INPUT"] and not out.any()
    assert ctrl.budget["faults"] == ["NON_FINITE_INPUT"]
    # the next good tick commands again, and nothing latched
    assert ctrl.tick([0.0, 0.0, 0.1])[0] < -5.0
    assert ctrl.faults == [] and ctrl.latched_error is None


def test_a_fault_gives_the_parts_safe_outputs():
    model = phs.Model.from_file(PART)
    model.set("plant.safe", -19.62)
    ctrl = model.controller(1000.0)
    assert ctrl.safe_outputs["plant.e"] == -19.62 and ctrl.safe_outputs["F_c"] == 0.0
    assert list(ctrl.safe_outputs) == ctrl.outputs
    ctrl.tick([0.0, 0.0, 0.1])
    out = ctrl.tick([float("nan"), 0.0, 0.1])
    assert ctrl.faults == ["NON_FINITE_INPUT"]
    assert out[ctrl.outputs.index("plant.e")] == -19.62 and not out[1:].any()


def test_a_step_that_fails_latches_until_reset():
    ctrl = tank(1000.0)
    first = ctrl.tick([0.0, 0.0, 0.1])
    # a displacement of 10³⁰⁰ m in a millisecond: the step's state is not finite
    assert not ctrl.tick([0.0, 1e300, 0.1]).any()
    assert ctrl.faults == ["STEP_FAILED"], ctrl.budget
    assert ctrl.latched_error, ctrl.latched_error
    assert not ctrl.tick([0.0, 0.0, 0.1]).any() and ctrl.faults == ["LATCHED"]
    ctrl.reset()
    assert ctrl.budget["ticks"] == 0 and ctrl.latched_error is None
    assert ctrl.tick([0.0, 0.0, 0.1]).tobytes() == first.tobytes()


def test_a_jump_the_tank_cannot_pay_is_overdrawn_and_keeps_the_commands():
    ctrl = tank(1000.0)
    assert ctrl.tick([0.0, 0.0, 0.2])[0] == pytest.approx(-20.0, abs=1e-12)
    out = ctrl.tick([0.0, 1e3, 0.2])
    assert ctrl.faults == ["OVERDRAWN"] and out.any(), ctrl.budget
    # the plant got 20 N × 10³ m; the tank paid what it had
    assert ctrl.budget["unbooked"] == pytest.approx(-2e4, rel=1e-3)


def test_bad_input_raises_before_the_tick_and_names_it():
    ctrl = tank(1000.0)
    with pytest.raises(ValueError, match=r"2 inputs given, the controller takes 3: plant\.f, plant\.f\.integral, x_d"):
        ctrl.tick([0.0, 0.0])
    with pytest.raises(KeyError, match=r"no input 'x_D'.*did you mean 'x_d'"):
        ctrl.tick({"plant.f": 0.0, "plant.f.integral": 0.0, "x_D": 0.1})
    with pytest.raises(KeyError, match=r"no value for x_d"):
        ctrl.tick({"plant.f": 0.0, "plant.f.integral": 0.0})
    with pytest.raises(TypeError, match="not a string"):
        ctrl.tick("0 0 0")
    with pytest.raises(TypeError, match=r"input 'x_d' = 'far': must be a number"):
        ctrl.tick({"plant.f": 0.0, "plant.f.integral": 0.0, "x_d": "far"})
    with pytest.raises(KeyError, match=r"no storage 'tnak'.*did you mean 'tank'"):
        ctrl.storage_energy("tnak")
    assert ctrl.budget["ticks"] == 0
    model = phs.Model.from_file(PART)
    for rate in [0.0, -1.0, float("inf"), float("nan")]:
        with pytest.raises(ValueError, match="rate="):
            model.controller(rate)
    with pytest.raises(ValueError, match="too low"):
        model.controller(1e-300)
    for what, bad in [("rate", True), ("rate", "1000"), ("law_rate", False), ("law_rate", "fast")]:
        kw = {"rate": 1000.0, what: bad}
        with pytest.raises(TypeError, match=f"{what}={bad!r}: must be a number \\(Hz\\)"):
            model.controller(kw.pop("rate"), **kw)
    with pytest.raises(ValueError, match=r"integrator=\"midpiont\".*did you mean 'midpoint'"):
        model.controller(1000.0, integrator="midpiont")
    for n in [0, -1, 1001, 2**64]:
        with pytest.raises(ValueError, match=f"max_iterations={n}: must be 1 to 1000"):
            model.controller(1000.0, max_iterations=n)
    for n in [True, 2.5, "50"]:
        with pytest.raises(TypeError, match="max_iterations=.*: must be a whole number"):
            model.controller(1000.0, max_iterations=n)
    with pytest.raises(TypeError, match=r"inputs\[0\] \('plant\.f'\) = True: must be a number"):
        tank(1000.0).tick([True, 0.0, 0.1])
    with pytest.raises(TypeError, match=r"inputs\[1\] \('plant\.f\.integral'\) = '0': must be a number"):
        tank(1000.0).tick([0.0, "0", 0.1])
    # numpy's booleans are not numbers either, alone or as an array
    with pytest.raises(TypeError, match=r"inputs\[0\] \('plant\.f'\) = (np\.)?True_?: must be a number"):
        tank(1000.0).tick([np.bool_(True), 0.0, 0.1])
    with pytest.raises(TypeError, match="are booleans, not measurements"):
        tank(1000.0).tick(np.array([1, 0, 1], dtype=bool))
    with pytest.raises(TypeError, match=r"storage_energy: a storage's name, not 1 \(the controller's storages: "):
        tank(1000.0).storage_energy(1)
    with pytest.raises(TypeError, match=r"input 'x_d' = True: must be a number"):
        tank(1000.0).tick({"plant.f": 0.0, "plant.f.integral": 0.0, "x_d": True})
    with pytest.raises(ValueError, match="integrator 'euler' does not keep this part's energy balance"):
        model.controller(1000.0, integrator="euler")
    with pytest.raises(ValueError, match="no open power port"):
        phs.Model.from_file(MODELS / "energy_tank_a.toml").controller(1000.0)


def test_the_law_is_sampled_at_the_ticks_unless_told_otherwise():
    assert tank(500.0).law_rate == 500.0
    assert tank(1000.0, law_rate=500.0).law_rate == 500.0
    assert tank(1000.0, law_rate=0.0).law_rate == 0.0
    # a rate set on the model is kept, never silently resampled
    assert phs.Model.from_file(PART).set("law_rate", 500.0).controller(1000.0).law_rate == 500.0
    with pytest.raises(phs.ModelError, match="ticks at 300.0 Hz"):
        phs.Model.from_file(PART).set("law_rate", 1000.0).controller(300.0)
    pi = phs.Model.from_file(MODELS / "parts" / "velocity_pi_controller.toml")
    assert pi.controller(1000.0).law_rate is None
    with pytest.raises(ValueError, match="law_rate=100.0"):
        pi.controller(1000.0, law_rate=100.0)
    # before the first tick the budget is the part's initial energy
    assert tank(1000.0).budget["stored"] == pytest.approx(6.0)


def test_a_law_rate_the_tick_does_not_divide_is_located_in_the_part_file():
    # the law sampled at 1 kHz, the ticks at 300 Hz: the law's period is not a whole number of
    # ticks
    with pytest.raises(phs.ModelError) as e:
        tank(300.0, law_rate=1000.0)
    assert e.value.file is not None and e.value.file.endswith("energy_tank_controller.toml"), str(e.value)
    assert e.value.line is not None and e.value.line >= 1, str(e.value)
    assert "whole number (≥ 1) of the controller's ticks at 300.0 Hz" in str(e.value), str(e.value)
    assert "or tick at a multiple of 1000.0 Hz" in str(e.value), str(e.value)


def test_a_tank_that_starts_empty_is_refused_whichever_value_is_set_first():
    # the part requires H0 > epsilon ([[require]]): checked when the controller is built, not at
    # each set, so raising epsilon first and H0 after is fine
    model = phs.Model.from_file(PART).set("H0", 0.005)
    with pytest.raises(phs.ModelError) as e:
        model.controller(1000.0)
    assert "requirement `H0 > epsilon` does not hold for the values it is built with (H0 = 0.005, epsilon = 0.01)" in str(e.value)
    assert e.value.file is not None and e.value.file.endswith("energy_tank_controller.toml"), str(e.value)
    model = phs.Model.from_file(PART).set("epsilon", 7.0).set("H0", 8.0)
    assert model.controller(1000.0).budget["stored"] == pytest.approx(8.0)
    # a value is a number, not a bool
    for bad in [True, "8"]:
        with pytest.raises(TypeError, match=r"set\(\"H0\", .*\): the value must be a number"):
            phs.Model.from_file(PART).set("H0", bad)


def test_a_controller_ticks_on_another_thread():
    here, there = tank(100.0), tank(100.0)
    inputs = [[0.02 * k, 0.001 * k * k, 0.5] for k in range(100)]
    want = [here.tick(i).tobytes() for i in inputs]
    got = []
    worker = threading.Thread(target=lambda: got.extend(there.tick(i).tobytes() for i in inputs))
    worker.start()
    worker.join()
    assert got == want
