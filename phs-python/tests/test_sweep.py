"""phs.sweep: the runner of `phs sweep`, its rows as columns of numpy arrays."""

import numpy as np
import phs
import pytest


def test_a_grid_of_limits(models):
    model = phs.Model.from_file(models / "energy_tank_a.toml")
    table = phs.sweep(
        model,
        grid={"ctrl.energy_limit": [2.0, 4.0, 6.0], "ctrl.power_limit": [1.0, 4.0]},
        metrics=["ctrl.law.E_tot:max", "ctrl.law.P_c:max"],
        t_end=1.0,
    )
    assert table["index"].tolist() == list(range(6))
    assert table["index"].dtype == np.int64 and table["steps"].dtype == np.int64
    assert table["ctrl.energy_limit"].tolist() == [2.0, 2.0, 4.0, 4.0, 6.0, 6.0]  # the last grid fastest
    assert table["ctrl.power_limit"].tolist() == [1.0, 4.0] * 3
    assert table["status"] == ["ok"] * 6
    assert table["balanced"].dtype == np.bool_ and table["balanced"].all() and table["passive"].all()
    assert (table["steps"] == 1000).all()
    # every limit holds with equality at most
    assert (table["max(ctrl.law.E_tot)"] <= table["ctrl.energy_limit"] + 1e-9).all()
    assert (table["max(ctrl.law.P_c)"] <= table["ctrl.power_limit"] + 1e-9).all()
    # one run of the sweep is the run with those values
    one = phs.Model.from_file(models / "energy_tank_a.toml")
    one.set("ctrl.energy_limit", 4.0).set("ctrl.power_limit", 1.0)
    run = one.simulate(t_end=1.0)
    assert table["max(ctrl.law.E_tot)"][2] == run.trace["ctrl.law.E_tot"].max()


def test_one_thread_and_all_cores_give_the_same_table(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    grid = {"k": np.linspace(10.0, 100.0, 4), "b": [0.5, 2.0]}
    a = phs.sweep(model, grid, metrics=["spring.q:maxabs"], jobs=1, t_end=0.5)
    b = phs.sweep(model, grid, metrics=["spring.q:maxabs"], jobs=0, t_end=0.5)
    for key in a:
        if key == "status":
            assert a[key] == b[key]
        else:
            np.testing.assert_array_equal(a[key], b[key])


def test_a_typo_fails_before_any_run(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    with pytest.raises(ValueError, match="grid kk"):
        phs.sweep(model, {"kk": [1.0]})
    with pytest.raises(ValueError, match="no column 'spring.x'"):
        phs.sweep(model, {"k": [1.0]}, metrics=["spring.x:max"])
    with pytest.raises(ValueError, match="'median' is not one of"):
        phs.sweep(model, {"k": [1.0]}, metrics=["spring.q:median"])
    with pytest.raises(ValueError, match="no values"):
        phs.sweep(model, {"k": []})
    # one metric as a string is one metric, not a list of its characters
    one = phs.sweep(model, {"k": [1.0]}, metrics="spring.q:final", t_end=0.01)
    assert "final(spring.q)" in one
    with pytest.raises(TypeError, match="unexpected keyword argument 'dtt'"):
        phs.sweep(model, {"k": [1.0]}, dtt=1e-3)


def test_an_invalid_first_value_is_a_row_as_a_later_one_is(models):
    m = phs.Model.from_file(models / "mass_spring_damper.toml")
    for grid in ({"k": [-1.0, 100.0]}, {"k": [100.0, -1.0]}):
        table = phs.sweep(m, grid, t_end=0.1)
        statuses = [s.split(":")[0] for s in table["status"]]
        assert sorted(statuses) == ["invalid", "ok"], (grid, list(table["status"]))
