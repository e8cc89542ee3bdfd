"""Mistakes as Python exceptions that say where and what to do; never a crash."""

import pathlib

import phs
import pytest

BAD = """\
name = "bad"

[[element]]
name = "spring"
type = "spring"
stifness = 1.0
"""


def test_a_model_error_has_its_file_line_column_and_help():
    with pytest.raises(phs.ModelError) as e:
        phs.Model.from_str(BAD, file="bad.toml").check()
    err = e.value
    assert (err.file, err.line, err.column) == ("bad.toml", 6, 1)
    assert err.message == "unknown field `stifness` for an element of type spring"
    assert "did you mean `stiffness`?" in err.help
    assert err.source_line == "stifness = 1.0"
    # the text is the diagnostic as the command prints it
    assert "--> bad.toml:6:1" in str(err)
    assert isinstance(err, phs.PhsError)


def test_a_missing_file_names_it(tmp_path):
    with pytest.raises(phs.ModelError, match="nothing.toml") as e:
        phs.Model.from_file(tmp_path / "nothing.toml")
    # about the file as a whole: no line or column to point at
    assert e.value.file.endswith("nothing.toml") and (e.value.line, e.value.column) == (None, None)


def test_a_directory_is_not_a_model(tmp_path):
    with pytest.raises(phs.ModelError):
        phs.Model.from_file(tmp_path)


def test_bad_keywords_are_refused_by_name(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    with pytest.raises(TypeError, match=r"unexpected keyword argument 't_ned'.*\(did you mean 't_end'\?\)"):
        model.simulate(t_ned=1.0)
    with pytest.raises(ValueError, match=r"^dt=-0\.1: "):
        model.simulate(dt=-0.1)
    with pytest.raises(ValueError, match="integrator=\"rk5\""):
        model.simulate(integrator="rk5")
    with pytest.raises(TypeError, match="t_end='long': must be a number"):
        model.simulate(t_end="long")
    with pytest.raises(ValueError, match=r"no column 'mass.pp' in the trace \(did you mean 'mass.p'\?\)"):
        model.simulate(columns=["t", "mass.pp"])


def test_an_unknown_parameter_lists_the_parameters(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    with pytest.raises(ValueError, match="has no parameter 'kk'.*its parameters: b, k, m"):
        model.set("kk", 1.0)
    with pytest.raises(TypeError, match="must be a number"):
        model.set("k", "stiff")
    model.set("k", 50.0)
    assert model.parameters["k"] == 50.0


def test_a_failed_run_keeps_what_it_computed():
    # a Newton that cannot converge in one iteration on a stiff nonlinear spring
    model = phs.Model.from_file(pathlib.Path(__file__).parent / "fixtures" / "newton_fails.toml")
    with pytest.raises(phs.SimulationError) as e:
        model.simulate()
    run = e.value.run
    assert isinstance(run, phs.Run)
    assert run.error is not None and run.rows >= 1
    assert run.trace["t"].shape == (run.rows,)
    # the steps it completed: one row each after the start's
    assert run.steps == run.rows - 1
    assert "rows up to there" in str(e.value)
