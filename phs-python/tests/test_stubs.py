"""The type stubs list every element type's builder, as the registry declares it today."""

import ast
import inspect

import phs
from phs import _stubgen
from conftest import ROOT

STUBS = ROOT / "phs-python" / "python" / "phs" / "_native.pyi"


def test_the_generated_block_is_up_to_date():
    text = STUBS.read_text(encoding="utf-8")
    block = text[text.index(_stubgen.BEGIN) + len(_stubgen.BEGIN) : text.index(_stubgen.END)]
    assert block == _stubgen.builder_stubs(), "run: python -m phs._stubgen phs-python/python/phs/_native.pyi"


def test_the_stubs_parse_and_name_what_the_module_has():
    tree = ast.parse(STUBS.read_text(encoding="utf-8"))
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name in ["Model", "System", "Run", "Ledger", "Audit", "Controller", "ModelError", "SimulationError", "AuditError"]:
        assert name in classes and hasattr(phs, name), name
    # every public method and property of the classes is in its stub
    for name in ["Model", "System", "Run", "Ledger", "Audit", "Controller"]:
        stubbed = {n.name for n in classes[name].body if isinstance(n, ast.FunctionDef)}
        public = {m for m, _ in inspect.getmembers(getattr(phs, name)) if not m.startswith("_")}
        assert public <= stubbed, (name, sorted(public - stubbed))
