# The type stub (btfkit.pyi) lists exactly the module's API, with the same parameter names,
# and the docstrings explain parameters, shapes and units.
import ast
import pathlib
import pydoc
import re

import btfkit

STUB = pathlib.Path(btfkit.__file__).with_name("btfkit.pyi")


def public(names):
    return {n for n in names if not n.startswith("_")}


def stub_tree():
    tree = ast.parse(STUB.read_text())
    functions, classes = {}, {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            functions.setdefault(node.name, []).append(node)
        elif isinstance(node, ast.ClassDef):
            classes[node.name] = {n.name: n for n in node.body if isinstance(n, ast.FunctionDef)}
    return functions, classes


def stub_parameters(fn):
    a = fn.args
    return [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs if p.arg != "self"]


def bound_parameters(obj, name):
    """Parameter names of each overload in pybind11's signature lines ("name(a: T, b: U = 1)")."""
    found = []
    for line in (obj.__doc__ or "").splitlines():
        m = re.match(rf"^(?:\d+\. )?{name}\((.*)\) ->", line.strip())
        if m:
            found.append([p for p in re.findall(r"(\w+):", m.group(1)) if p != "self"])
    return found


def test_stub_lists_the_module():
    assert STUB.exists(), "btfkit.pyi is not installed beside the module"
    functions, classes = stub_tree()
    module_classes = {n for n in public(dir(btfkit)) if isinstance(getattr(btfkit, n), type)}
    module_functions = public(dir(btfkit)) - module_classes
    assert set(functions) == module_functions
    assert set(classes) == module_classes
    for cls, members in classes.items():
        real = public(dir(getattr(btfkit, cls)))
        assert public(members) == real, cls
        for name, fn in members.items():
            attr = getattr(getattr(btfkit, cls), name)
            if isinstance(attr, property) or name.startswith("_"):
                continue
            assert stub_parameters(fn) in bound_parameters(attr, name), f"{cls}.{name}"
    for name, overloads in functions.items():
        bound = bound_parameters(getattr(btfkit, name), name)
        for fn in overloads:
            params = stub_parameters(fn)
            if name == "render":  # one binding, two typed forms: each a subset of its names
                assert set(params) <= set(bound[0]), name
            else:
                assert params in bound, name


def test_docstrings_explain_the_api():
    text = pydoc.render_doc(btfkit.fit, renderer=pydoc.plaintext)
    for words in ["ranks", "energy", "hooi", "mask", "(V, L, H, W, C)", "degrees", "GIL",
                  "ValueError"]:
        assert words in text, words
    synth = pydoc.render_doc(btfkit.Model.synthesize, renderer=pydoc.plaintext)
    assert "(..., H, W, C)" in synth and "degrees" in synth and "btf synth" in synth
    assert "(V, L, H, W, C)" in btfkit.Dataset.data.__doc__
    assert "no copy" in btfkit.Dataset.__doc__
    for name in ["sampling", "plan", "render", "read_image", "write_image"]:
        assert len(getattr(btfkit, name).__doc__) > 200, name
    assert "(theta, phi) in degrees" in btfkit.__doc__
