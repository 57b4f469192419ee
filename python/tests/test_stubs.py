"""The type stubs (python/biped.pyi) name what the module has: every class, function and
method, with the same keyword arguments."""

import ast
import inspect

import biped
from conftest import ROOT

STUB = ast.parse((ROOT / "python/biped.pyi").read_text())


def stub_items():
    for node in STUB.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            yield node


def params(fn):
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n != "self"]


def test_every_public_name_is_stubbed():
    stubbed = {n.name for n in stub_items()} | {
        t.target.id for t in STUB.body if isinstance(t, ast.AnnAssign)
    }
    # `biped.biped` is the extension module inside the installed package.
    public = {n for n in dir(biped) if not n.startswith("_")} - {"biped"}
    assert public - stubbed == set()
    assert {n for n in stubbed if n[0] != "_"} - public - {"ArrayLike", "Array", "PathLike"} == set()


def test_functions_and_methods_match():
    for node in stub_items():
        obj = getattr(biped, node.name)
        if isinstance(node, ast.FunctionDef):
            assert params(node) == list(inspect.signature(obj).parameters), node.name
            continue
        for item in node.body:
            if not isinstance(item, ast.FunctionDef) or item.name.startswith("__"):
                continue
            attr = getattr(obj, item.name)
            assert attr is not None, (node.name, item.name)
            if callable(attr) and not isinstance(attr, property):
                sig = inspect.signature(attr)
                got = [p for p in sig.parameters if p != "self"]
                assert params(item) == got, (node.name, item.name)
        # Every public attribute of the class is in its stub (or its stubbed base's).
        classes = {n.name: n for n in stub_items() if isinstance(n, ast.ClassDef)}
        bodies = [node.body] + [classes[b.id].body for b in node.bases if b.id in classes]
        stubbed = {i.name for b in bodies for i in b if isinstance(i, ast.FunctionDef)} | {
            i.target.id for b in bodies for i in b if isinstance(i, ast.AnnAssign)
        }
        assert {a for a in dir(obj) if not a.startswith("_")} - stubbed == set(), node.name


def test_docstrings():
    for name in ("walk", "tune", "ocp", "cycle", "ilqr_walk", "mpc_walk", "schedule_walk", "Model",
                 "Walk", "Ocp", "IlqrWalk", "MpcWalk", "ScheduleWalk"):
        assert getattr(biped, name).__doc__
    assert "eq 18" in biped.Model.forward_dynamics.__doc__
    assert issubclass(biped.IlqrWalk, biped.Walk) and issubclass(biped.MpcWalk, biped.Walk)
    assert issubclass(biped.ScheduleWalk, biped.Walk)
