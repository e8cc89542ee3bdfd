"""The listings of the book's chapter "phs from Python" (book/src/python.md includes them by
their anchors), each a test."""

import pathlib

import numpy as np
import phs
import pytest

MODELS = pathlib.Path(__file__).resolve().parents[2] / "examples" / "models"


def test_load_and_simulate():
    # ANCHOR: simulate
    import phs

    model = phs.Model.from_file(MODELS / "energy_tank_a.toml")
    model.set("ctrl.power_limit", 2.0)  # as `phs simulate --set ctrl.power_limit=2`
    run = model.simulate(t_end=1.0)  # the file's [simulation], t_end overridden
    x = run.trace["ctrl.position.q"]  # numpy float64 arrays, one per column
    e_tot = run.trace["ctrl.law.E_tot"]
    print(run)  # phs.Run(1000 steps of discrete-gradient to t = 1 s, 1001 rows × 22 columns, finished)
    print(f"max E_tot = {e_tot.max():.3f} J, x(1 s) = {x[-1]:.3f} m")
    # ANCHOR_END: simulate
    assert run.steps == 1000 and run.rows == 1001 and len(run.columns) == 22
    assert e_tot.max() <= 6.0 + 1e-9
    assert x.dtype == np.float64


def test_the_compiled_system():
    # ANCHOR: check
    sys = phs.Model.from_file(MODELS / "mass_spring_damper.toml").check()
    print(sys.states)  # ['mass.p', 'spring.q']
    print(sys.J)  # [[ 0. -1.] [ 1.  0.]]   skew
    print(sys.R)  # [[2. 0.] [0. 0.]]       the damper, on the momentum
    print(sys.G)  # [[1.] [0.]]             the force
    print(sys.Q)  # [[  1.   0.] [  0. 100.]]   H = ½ xᵀ Q x: 1/m and k
    # ANCHOR_END: check
    np.testing.assert_array_equal(sys.J, [[0.0, -1.0], [1.0, 0.0]])
    np.testing.assert_array_equal(sys.G, [[1.0], [0.0]])


# ANCHOR: pytest
def test_the_tank_loop_is_lossless_and_closed():
    run = phs.Model.from_file(MODELS / "energy_tank_a.toml").simulate()
    run.assert_power_balance(1e-12)  # every step: |ΔH + D − S| ≤ 1e-12 × the energy scale
    run.assert_no_external_supply()  # nothing came from outside
    mtf = run.ledger.elements["ctrl.mtf"]
    assert abs(mtf["stored"]) < 1e-12  # the modulated transformer keeps nothing


def test_explicit_euler_is_caught():
    run = phs.Model.from_file(MODELS / "mass_spring_damper.toml").simulate(integrator="euler", dt=0.05)
    with pytest.raises(phs.AuditError, match="passivity violated"):
        run.assert_passive()
    assert any(f["kind"] == "created" for f in run.audit().findings)
# ANCHOR_END: pytest


def test_errors_say_where():
    # ANCHOR: errors
    try:
        phs.Model.from_str('[[element]]\nname = "s"\ntype = "spring"\nstifness = 1.0\n', file="m.toml").check()
    except phs.ModelError as e:
        print(e.file, e.line, e.column)  # m.toml 4 1
        print(e.help)  # did you mean `stiffness`? (fields of spring: stiffness, initial)
    # ANCHOR_END: errors
        assert (e.file, e.line, e.column) == ("m.toml", 4, 1)
    else:
        raise AssertionError("no ModelError")


def test_a_sweep():
    # ANCHOR: sweep
    model = phs.Model.from_file(MODELS / "energy_tank_a.toml")
    table = phs.sweep(
        model,
        grid={"ctrl.energy_limit": [2.0, 4.0, 6.0], "ctrl.power_limit": [1.0, 2.0, 4.0]},
        metrics=["ctrl.law.E_tot:max"],
        t_end=1.0,
    )  # 9 runs on every core, the interpreter released
    worst = table["max(ctrl.law.E_tot)"] - table["ctrl.energy_limit"]
    print(f"{len(table['index'])} runs, all passive: {table['passive'].all()}, worst margin {worst.max():.2e} J")
    # ANCHOR_END: sweep
    assert len(table["index"]) == 9 and table["passive"].all() and worst.max() <= 1e-9


def test_built_in_python():
    # ANCHOR: build
    model = (
        phs.Model("oscillator")
        .parameter("k", 100.0)
        .add_one_junction("v")  # type "1"
        .add_mass("mass", mass=1.0, initial=0.5)  # p(0) = 0.5 kg·m/s
        .add_spring("spring", stiffness="k")
        .add_damper("damper", damping=0.5)
        .bond("v", "mass")
        .bond("v", "spring")
        .bond("v", "damper")
    )
    run = model.simulate(t_end=10.0, dt=1e-3)
    lost = run.ledger.elements["damper"]["dissipated"]
    print(f"H(0) = {run.ledger.initial_energy} J, dissipated {lost:.6f} J")  # H(0) = 0.125 J, …
    print(model.to_toml())  # the same model as a model file
    # ANCHOR_END: build
    assert run.ledger.initial_energy == 0.125
    assert lost == pytest.approx(0.125 - run.ledger.final_energy, abs=1e-12)


def test_a_controller_ticked_from_python():
    # ANCHOR: controller
    import phs

    part = phs.Model.from_file(MODELS / "parts" / "energy_tank_controller.toml")
    ctrl = part.controller(1000.0)  # ticks at 1 kHz; its law sampled at each tick
    print(ctrl.inputs)  # ['plant.f', 'plant.f.integral', 'x_d']
    mass, period = 1.0, ctrl.period
    p = x = force = 0.0
    lowest = ctrl.storage_energy("tank")
    for k in range(1000):  # one second of a 1 kg mass, held to x_d = 0.5 m
        if k > 0:  # the plant's step over the last period, the force held
            p_next = p + period * force
            x += period * (p + p_next) / (2 * mass)
            p = p_next
        out = ctrl.tick({"plant.f": p / mass, "plant.f.integral": x, "x_d": 0.5})
        if ctrl.faults:  # zero commands and a flag, never an exception
            raise RuntimeError(f"tick {k}: {ctrl.faults}: {ctrl.latched_error}")
        force = -out[0]  # plant.e is the effort into the controller
        lowest = min(lowest, ctrl.storage_energy("tank"))
    b = ctrl.budget
    print(f"x = {x:.4f} m; the tank went down to {lowest:.4f} J and holds {b['stored']:.4f} J")
    # ANCHOR_END: controller
    assert abs(0.5 * p * p + b["supplied"]) < 1e-12
    assert abs(b["stored"] - 6.0 - b["supplied"] + b["dissipated"]) < 1e-12
    assert 0.4 < x < 0.6 and lowest < 5.9, (x, lowest)
