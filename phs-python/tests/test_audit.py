"""The energy-audit examples of the book's chapter "Writing energy-audit tests", as pytest
tests: each assertion passes where the Rust one passes, and fails with the Rust message where
the Rust one panics."""

import phs
import pytest


def test_balance_and_passivity_of_a_pendulum(models):
    run = phs.Model.from_file(models / "pendulum.toml").simulate()
    run.assert_power_balance(1e-12)  # exact per step for any H
    run.assert_passive()


def test_the_dampers_books(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    run = model.simulate(t_end=20.0)
    books = run.ledger.elements
    damper, source = books["damper"], books["force.e"]
    assert damper["kind"] == "dissipator" and source["kind"] == "input"
    stored = sum(e["stored"] for e in books.values() if e["kind"] == "storage")
    # what the source supplied is what was stored plus what the damper dissipated
    assert stored + damper["dissipated"] - source["supplied"] == pytest.approx(0.0, abs=1e-10)
    assert damper["dissipated"] > 0.0


def test_passive_with_respect_to_the_source_and_not_closed(models):
    run = phs.Model.from_file(models / "series_rlc.toml").simulate(t_end=0.5, watch_ports=["source.e"])
    run.assert_passive(ports=["source.e"])
    closed = run.audit(closed=True)
    assert not closed.passive and not closed
    assert any(f["kind"] == "supplied" and f["input"] == "source.e" for f in closed.findings)
    with pytest.raises(phs.AuditError) as failed:
        run.assert_no_external_supply()
    # the Rust assertion's message: `passivity w.r.t. [] violated (discrete-gradient):` and the audit
    assert str(failed.value).startswith("passivity w.r.t. [] violated (discrete-gradient):\n")
    assert str(failed.value.audit) in str(failed.value)
    assert isinstance(failed.value, AssertionError)


def test_an_unwatched_port_set_says_how_to_watch_it(models):
    model = phs.Model.from_file(models / "series_rlc.toml")
    run = model.simulate(t_end=0.01)
    run.audit(ports=["source.e"])  # all inputs: always tracked
    with pytest.raises(ValueError, match="no input 'source.f'"):
        run.audit(ports=["source.f"])


def test_explicit_euler_fails_and_the_audit_blames_the_integrator(models):
    run = phs.Model.from_file(models / "mass_spring_damper.toml").simulate(
        integrator="euler", dt=0.05, t_end=10.0
    )
    audit = run.audit()
    assert not audit.ok
    kinds = {f["kind"] for f in audit.findings}
    assert "created" in kinds
    assert any(f["kind"] == "unbalanced" and f["consistent"] is False for f in audit.findings)
    with pytest.raises(phs.AuditError, match=r"^power balance violated \(euler\):"):
        run.assert_power_balance(1e-12)
    with pytest.raises(phs.AuditError, match=r"^passivity violated \(euler\):"):
        run.assert_passive()


def test_the_ledger_table_is_the_commands(models):
    run = phs.Model.from_file(models / "mass_spring_damper.toml").simulate(t_end=1.0)
    table = str(run.ledger)
    assert "damper" in table and "storage" in table
    assert "verdict: balanced and passive" in str(run.audit())
    d = run.ledger.to_dict()
    assert d["integrator"] == "discrete-gradient" and d["n_steps"] == 1000
