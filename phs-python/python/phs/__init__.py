"""phs: port-Hamiltonian systems, from Python.

Compose physical systems and controllers out of energy-storing, energy-dissipating and
energy-routing parts (a model file, or a model built here element by element), compile them
into ``ẋ = (J − R)∇H + G u, y = Gᵀ∇H``, simulate them with integrators that keep the energy
balance exact, and audit the run: every joule booked per element, passivity checked.

    import phs
    model = phs.Model.from_file("examples/models/energy_tank_a.toml")
    model.set("ctrl.energy_limit", 4.0)
    run = model.simulate(t_end=1.0)
    run.trace["ctrl.law.E_tot"].max()       # a numpy array per trace column
    run.assert_passive()                    # AuditError (an AssertionError) if it is not

The numerics are the Rust library's (``phs-python`` binds it); the messages, verdicts and
numbers are the same as those of the ``phs`` command and of the Rust assertions.
"""

import difflib as _difflib
import inspect as _inspect
import keyword as _keyword
from typing import Any as _Any
from typing import Callable as _Callable
from typing import Dict as _Dict
from typing import List as _List

from ._native import (
    AUDIT_TOLERANCE,
    Audit,
    AuditError,
    Controller,
    Interrupted,
    Ledger,
    Model,
    ModelError,
    PhsError,
    Run,
    SimulationError,
    System,
    __version__,
    element_types,
    sweep,
)

__all__ = [
    "AUDIT_TOLERANCE",
    "Audit",
    "AuditError",
    "Controller",
    "Interrupted",
    "Ledger",
    "Model",
    "ModelError",
    "PhsError",
    "Run",
    "SimulationError",
    "System",
    "__version__",
    "builder_name",
    "element_types",
    "sweep",
    "types",
]


def types() -> _Dict[str, _Dict[str, _Any]]:
    """Every element type of the model-file language, by name (``phs types`` prints the same):
    a dict of dicts with its summary, fields (with units, defaults and docs), ports, signals,
    states and its ``description``. (``element_types()`` is the same as a list, in the
    registry's order.)"""
    return {t["name"]: t for t in element_types()}


_JUNCTIONS = {"0": "zero_junction", "1": "one_junction"}


def builder_name(type_name: str) -> str:
    """The ``Model`` method that adds an element of ``type_name``: ``add_spring`` for
    ``spring``, ``add_one_junction`` for ``1``, ``add_zero_junction`` for ``0``."""
    return "add_" + _JUNCTIONS.get(type_name, type_name)


def _keyword_field(name: str) -> bool:
    """A field that can be passed as a Python keyword (``stiffness``, not ``from`` or ``1``); the
    others go through ``Model.element(name, type, **{"from": …})``."""
    return name.isidentifier() and not _keyword.iskeyword(name)


def _adder(decl: _Dict[str, _Any]) -> _Callable[..., Model]:
    """The builder method of one element type, generated from its declaration in the
    registry: its keywords are the type's fields, an unknown one is a TypeError that says
    which fields there are (and the nearest), a required one left out is one too."""
    type_name: str = decl["name"]
    fields: _List[_Dict[str, _Any]] = decl["fields"]
    known = [f["name"] for f in fields]
    required = [f["name"] for f in fields if f["default"] is None]
    method = builder_name(type_name)

    def add(self: Model, name: str, **values: _Any) -> Model:
        for key in values:
            if key not in known:
                near = _difflib.get_close_matches(key, known, n=1)
                hint = f"; did you mean '{near[0]}'?" if near else ""
                listed = ", ".join(known) if known else "none"
                raise TypeError(
                    f"{method}() got an unexpected field '{key}' for an element of type {type_name}{hint} "
                    f"(fields of {type_name}: {listed})"
                )
        missing = [k for k in required if k not in values]
        if missing:
            raise TypeError(f"{method}({name!r}): the {type_name} needs the field(s) {', '.join(missing)}")
        return self.element(name, type_name, **values)

    params = [
        _inspect.Parameter("self", _inspect.Parameter.POSITIONAL_OR_KEYWORD),
        _inspect.Parameter("name", _inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation=str),
    ]
    for f in fields:
        if _keyword_field(f["name"]):
            default = _inspect.Parameter.empty if f["default"] is None else None
            params.append(_inspect.Parameter(f["name"], _inspect.Parameter.KEYWORD_ONLY, default=default))
    add.__signature__ = _inspect.Signature(params, return_annotation=Model)  # type: ignore[attr-defined]
    add.__doc__ = f"Adds an element of type {decl['description']}returns the model (for chaining)."
    add.__name__ = method
    add.__qualname__ = f"Model.{method}"
    return add


for _decl in element_types():
    setattr(Model, builder_name(_decl["name"]), _adder(_decl))
del _decl
