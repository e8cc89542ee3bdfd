"""The trace as numpy arrays: one float64 array per column, the run's own memory."""

import numpy as np
import phs


def test_columns_shapes_and_dtypes(models):
    run = phs.Model.from_file(models / "mass_spring_damper.toml").simulate(t_end=1.0, dt=1e-3)
    assert run.columns[0] == "t"
    assert list(run.trace) == run.columns
    for name, column in run.trace.items():
        assert isinstance(column, np.ndarray), name
        assert column.dtype == np.float64 and column.shape == (1001,), name
        assert column.flags["C_CONTIGUOUS"], name
    assert run.trace["t"][-1] == 1.0
    assert run["mass.p"] is not None
    np.testing.assert_array_equal(run["t"], run.trace["t"])


def test_selected_columns_only(models):
    run = phs.Model.from_file(models / "mass_spring_damper.toml").simulate(columns=["t", "spring.q"], t_end=0.1)
    assert run.columns == ["t", "spring.q"]


def test_a_million_rows_are_not_copied(models):
    model = phs.Model.from_file(models / "mass_spring_damper.toml")
    run = model.simulate(t_end=1000.0, dt=1e-3, columns=["t", "mass.p"])
    t = run.trace["t"]
    assert t.shape == (1_000_001,)
    # numpy does not own the memory: it is a contiguous view of the buffer the run recorded
    # into, handed over as is (the root of its bases is Rust's, not an array numpy allocated)
    assert t.flags["C_CONTIGUOUS"] and not t.flags["OWNDATA"]
    root = t
    while isinstance(root.base, np.ndarray):
        root = root.base
    assert root.base is not None and not isinstance(root.base, np.ndarray)
    assert np.shares_memory(root, run.trace["mass.p"])  # one buffer for all the columns
    assert t[-1] == 1000.0


def test_an_unknown_column_names_the_nearest(models):
    run = phs.Model.from_file(models / "mass_spring_damper.toml").simulate(t_end=0.01)
    try:
        run["mass.q"]
    except KeyError as e:
        assert "(did you mean 'mass.p'?)" in str(e)
    else:
        raise AssertionError("no KeyError")


def test_the_system_as_arrays(models):
    sys = phs.Model.from_file(models / "mass_spring_damper.toml").check()
    assert sys.states == ["mass.p", "spring.q"]
    assert sys.inputs == ["force.e"] and sys.outputs == ["force.f"]
    np.testing.assert_array_equal(sys.J, -sys.J.T)
    assert sys.J.shape == (2, 2) and sys.G.shape == (2, 1)
    np.testing.assert_array_equal(sys.R, [[2.0, 0.0], [0.0, 0.0]])  # b on the momentum
    np.testing.assert_array_equal(sys.Q, np.diag([1.0, 100.0]))  # 1/m, k
    x = np.array([0.5, 0.1])
    assert sys.hamiltonian(x) == 0.5 * x @ sys.Q @ x
    np.testing.assert_array_equal(sys.gradient(x), sys.Q @ x)
    assert "t" in sys.columns and sys.H0 == 0.0
