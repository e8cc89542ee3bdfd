"""Models built in Python, with the builder methods generated from the element registry."""

import inspect

import numpy as np
import phs
import pytest


def msd() -> phs.Model:
    return (
        phs.Model("mass-spring-damper")
        .parameter("m", 1.0)
        .parameter("k", 100.0)
        .parameter("b", 2.0)
        .add_one_junction("v")
        .add_se("force", value={"kind": "step", "time": 0.0, "after": 1.0})
        .add_mass("mass", mass="m")
        .add_spring("spring", stiffness="k")
        .add_damper("damper", damping="b")
        .bond("force", "v")
        .bond("v", "mass")
        .bond("v", "spring")
        .bond("v", "damper")
    )


def test_a_built_model_runs_as_its_file_does(models):
    built = msd().simulate(t_end=1.0, dt=1e-4)
    from_file = phs.Model.from_file(models / "mass_spring_damper.toml").simulate(t_end=1.0, dt=1e-4)
    for column in ["t", "mass.p", "spring.q", "H", "dissipated", "supplied"]:
        np.testing.assert_array_equal(built.trace[column], from_file.trace[column])


def test_every_element_type_has_a_builder_with_its_fields():
    types = phs.types()
    assert len(types) >= 50 and "spring" in types and "energy_tank_controller" in types
    for name, decl in types.items():
        method = getattr(phs.Model, phs.builder_name(name))
        params = inspect.signature(method).parameters
        for field in decl["fields"]:
            if field["name"].isidentifier():
                assert field["name"] in params, (name, field["name"])
                assert (params[field["name"]].default is inspect.Parameter.empty) == (field["default"] is None)
        assert decl["summary"] in method.__doc__


def test_a_misspelled_field_is_refused_with_the_nearest():
    with pytest.raises(TypeError, match="unexpected field 'stifness'.*did you mean 'stiffness'"):
        phs.Model().add_spring("s", stifness=1.0)
    with pytest.raises(TypeError, match="needs the field"):
        phs.Model().add_spring("s")
    with pytest.raises(TypeError, match="element 's', field 'stiffness'"):
        phs.Model().element("s", "spring", stiffness=object())


def test_a_compile_error_names_the_element():
    model = phs.Model().add_one_junction("v").add_spring("s", stiffness="kk").bond("v", "s")
    with pytest.raises(phs.ModelError, match="unknown parameter 'kk' in `stiffness` of 's'") as e:
        model.check()
    # a model built in code has no file to point into
    assert (e.value.file, e.value.line, e.value.column) == (None, None, None)
    assert "(in a model built in code)" in str(e.value)


def test_parts_and_round_trip_through_toml():
    cell = (
        phs.Model("cell")
        .parameter("m", 1.0)
        .add_port("left", variable="effort")
        .add_one_junction("v")
        .add_mass("mass", mass="m", initial=0.25)
        .add_damper("damper", damping=0.5)
        # power passes through the port: in from the cell's junction, out to the wall
        .bond("v", "left")
        .bond("v", "mass")
        .bond("v", "damper")
    )
    model = (
        phs.Model("one cell")
        .subsystem("cell", cell)
        .add_subsystem("a", of="cell", params={"m": 2.0})
        .add_spring("wall", stiffness=20.0)
        .bond("a.left", "wall")
    )
    sys = model.check()
    assert sys.states == ["a.mass.p", "wall.q"]
    back = phs.Model.from_str(model.to_toml())
    assert back.to_toml() == model.to_toml()
    np.testing.assert_array_equal(back.simulate(t_end=0.1).trace["H"], model.simulate(t_end=0.1).trace["H"])


def test_a_requirement_between_parameters_is_checked_when_the_model_is_built():
    model = msd().parameter("k_max", 150.0).require("k < k_max", "the spring must stay below its rating")
    assert model.requirements == [("k < k_max", "the spring must stay below its rating")]
    model.simulate(t_end=0.01, dt=1e-3)
    model.set("k", 200.0)
    with pytest.raises(phs.ModelError, match=r"requirement `k < k_max` does not hold for the values it is built with \(k = 200, k_max = 150\): the spring"):
        model.simulate(t_end=0.01, dt=1e-3)
    model.set("k_max", 300.0).simulate(t_end=0.01, dt=1e-3)
    # written as a file's [[require]], and read back
    text = model.to_toml()
    assert '[[require]]\ncondition = "k < k_max"' in text
    assert phs.Model.from_str(text).requirements == model.requirements
    # a condition that is not an expression of the parameters is an error at build, naming it
    with pytest.raises(phs.ModelError, match=r"unknown variable 'k_maxx'; did you mean 'k_max'\?"):
        msd().parameter("k_max", 150.0).require("k < k_maxx").simulate(t_end=0.01, dt=1e-3)


def test_a_parameter_given_again_stays_within_its_declared_bounds():
    model = phs.Model.from_str('[parameters]\nk = { default = 2.0, min = 0.0 }\n')
    with pytest.raises(ValueError, match=r'parameter\("k", -1.0\): must be ≥ 0'):
        model.parameter("k", -1.0)
    # and so the model written back reads again
    assert phs.Model.from_str(model.parameter("k", 3.0).to_toml()).parameters == {"k": 3.0}
