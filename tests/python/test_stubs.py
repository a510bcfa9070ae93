"""The type stubs name what the module has, no more and no less: an editor's completion and
checks follow the real API."""

import ast
import pathlib

import subslam
from subslam import _subslam

STUB = pathlib.Path(subslam.__file__).with_name("__init__.pyi")


def stub_tree():
    tree = ast.parse(STUB.read_text())
    functions, classes = set(), {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            functions.add(node.name)
        elif isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign):
                    members.add(item.target.id)
                elif isinstance(item, ast.Assign):
                    members.update(t.id for t in item.targets)
            classes[node.name] = members
    return functions, classes


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_stub_lists_every_public_name():
    functions, classes = stub_tree()
    module = public(dir(_subslam)) - {"Error"}
    assert module == (functions | set(classes)) - {"Error"}


def test_stub_lists_every_class_member():
    _, classes = stub_tree()
    for name, members in classes.items():
        cls = getattr(subslam, name)
        if isinstance(cls, type) and issubclass(cls, BaseException):
            continue
        real = public(dir(cls))
        if hasattr(cls, "__members__"):  # a pybind11 enum: its values, not its machinery
            real = set(cls.__members__)
            members = {m for m in members if not m.startswith("_")}
        assert public(members) == real, name
