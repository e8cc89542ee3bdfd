"""Scenario A from Python gives the README's numbers (the Rust example's), and its audit."""

import phs
import pytest
import scenario_a  # examples/python/scenario_a.py


@pytest.fixture(scope="module")
def run():
    return phs.Model.from_file(scenario_a.MODEL).simulate()


def test_the_readme_numbers(run):
    s = scenario_a.summary(run, mass=1.0)
    # the README's lines, to the digits it prints
    assert f"{s['t_power_limit_first']:.3f}" == "0.163"
    assert f"{s['t_energy_limit_first']:.3f}" == "0.222"
    assert f"{s['max_E_tot']:.6f}" == "6.000000"
    assert f"{s['max_P_c']:.6f}" == "4.000000"
    assert f"{s['max_delivered_power']:.6f}" == "4.000000"
    assert f"{s['min_k_c']:.3f}" == "21.749"
    assert f"{s['max_b']:.3f}" == "34.361"
    assert s["gated_steps"] == 0
    assert f"{s['min_H_tank']:.6f}" == "4.988294"
    assert scenario_a.rust_e(s["final_position_error"], 3) == "-2.181e-9"
    assert s["max_H_total_drift"] < 1e-12
    assert s["max_step_residual"] < 1e-14


def test_the_closed_loop_is_lossless_and_takes_nothing_from_outside(run):
    run.assert_power_balance(1e-12)
    run.assert_passive()
    run.assert_no_external_supply()
    books = run.ledger.elements
    assert books["ctrl.mtf"]["kind"] == "two-port"
    assert abs(books["ctrl.mtf"]["stored"]) < 1e-12  # the MTF keeps nothing
    # it routed nothing net, but carried the tank's energy to the mass and back
    assert abs(books["ctrl.mtf"]["routed"]) < 1e-13
    assert books["ctrl.mtf"]["through"] == pytest.approx(2.486658205, rel=1e-9)
    assert books["ctrl.tank"]["initial"] == pytest.approx(6.0)


def test_the_summary_is_the_ledgers(run):
    s = run.summary
    assert s["steps"] == 3000 and s["rows"] == 3001 and s["final_time"] == 3.0
    assert s["integrator"] == "discrete-gradient" and s["dt"] == 1e-3
    assert s["initial_energy"] == run.ledger.initial_energy
    assert s["balanced"] and s["passive"] and s["error"] is None


def test_the_example_script_prints_the_rust_examples_lines(capsys, tmp_path):
    import sys

    sys.argv = ["scenario_a.py", "--plot", str(tmp_path / "fig3.png")]
    scenario_a.main()
    out = capsys.readouterr().out
    assert "power limit binds first at 0.163 s, energy limit binds first at 0.222 s" in out
    assert "min k_c = 21.749 N/m, max b = 34.361 N·s/m, gated steps = 0, min H_tank = 4.988294 J" in out
    assert "final position error = -2.181e-9 m" in out
