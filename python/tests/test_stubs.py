"""The type stubs (dexspace/__init__.pyi) match the module: every public name of the
module has a stub entry and every stub entry a name, class by class with the same
members, properties as properties, static methods as static methods, and each function's
parameters (names, kinds, literal defaults) as the extension reports them. And `help()`
has a text for every public name, with units where there are any."""

import ast
import inspect
import pathlib

import pytest

import dexspace as ds

STUB = pathlib.Path(ds.__file__).with_name("__init__.pyi")
# Dunder and display hooks that are part of the API (the rest of `_…` is private).
SPECIAL = {"__len__", "_repr_html_", "__version__"}


def public(names):
    return {n for n in names if not n.startswith("_") or n in SPECIAL}


def decorators(node):
    return {d.id for d in node.decorator_list if isinstance(d, ast.Name)}


def stub_tree():
    return ast.parse(STUB.read_text(encoding="utf-8"))


def top_level(tree):
    """The stub's module names: classes, functions and annotated values (`name: type`).
    A plain assignment (`FloatArray = npt.NDArray[...]`) is a type alias of the stub,
    not a name of the module."""
    names = {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
    return {k: v for k, v in names.items() if k in public([k])}


def members(cls_node):
    """Stub members of a class: name -> list of its FunctionDefs (overloads included)."""
    out = {}
    for node in cls_node.body:
        if isinstance(node, ast.FunctionDef):
            out.setdefault(node.name, []).append(node)
    return {k: v for k, v in out.items() if k in public([k])}


def test_every_public_name_has_a_stub_entry_and_back():
    stubbed = set(top_level(stub_tree()))
    runtime = public(dir(ds))
    assert set(ds.__all__) == runtime
    assert stubbed == runtime, f"only in the module: {runtime - stubbed}; only in the stub: {stubbed - runtime}"


def runtime_members(cls):
    return public(n for n in vars(cls) if n not in ("__doc__", "__module__", "__new__", "__repr__"))


@pytest.mark.parametrize("name", [n for n, v in top_level(stub_tree()).items() if isinstance(v, ast.ClassDef)])
def test_classes_have_the_same_members(name):
    cls = getattr(ds, name)
    node = top_level(stub_tree())[name]
    stub = members(node)
    assert set(stub) == runtime_members(cls), name
    for member, defs in stub.items():
        raw = inspect.getattr_static(cls, member)
        is_property = "property" in decorators(defs[0])
        assert is_property == inspect.isdatadescriptor(raw), f"{name}.{member}: property in one only"
        assert ("staticmethod" in decorators(defs[0])) == isinstance(raw, staticmethod), f"{name}.{member}"
        if not is_property and member != "__len__":
            for d in defs:
                check_signature(getattr(cls, member), d, f"{name}.{member}")


@pytest.mark.parametrize("name", [n for n, v in top_level(stub_tree()).items() if isinstance(v, ast.FunctionDef)])
def test_functions_have_the_stubs_signature(name):
    check_signature(getattr(ds, name), top_level(stub_tree())[name], name)


KINDS = {"posonly": inspect.Parameter.POSITIONAL_ONLY, "args": inspect.Parameter.POSITIONAL_OR_KEYWORD,
         "kwonly": inspect.Parameter.KEYWORD_ONLY}


def stub_parameters(fn):
    a = fn.args
    params = [(p.arg, KINDS["posonly"]) for p in a.posonlyargs] + [(p.arg, KINDS["args"]) for p in a.args]
    defaults = [None] * (len(params) - len(a.defaults)) + list(a.defaults)
    params += [(p.arg, KINDS["kwonly"]) for p in a.kwonlyargs]
    defaults += list(a.kw_defaults)
    return [(n, k, d) for (n, k), d in zip(params, defaults) if n != "self"]


def check_signature(obj, fn, what):
    runtime = [p for p in inspect.signature(obj).parameters.values() if p.name != "self"]
    stub = stub_parameters(fn)
    assert [p.name for p in runtime] == [n for n, _, _ in stub], what
    for p, (n, kind, default) in zip(runtime, stub):
        assert p.kind == kind, f"{what}({n}) kind"
        assert (p.default is inspect.Parameter.empty) == (default is None), f"{what}({n}) default"
        if default is not None and p.default is not Ellipsis:
            assert ast.literal_eval(default) == p.default, f"{what}({n}) default"


def api():
    """Every public function, method and property: (qualified name, object)."""
    for name in sorted(set(ds.__all__) - {"__version__", "BUILTIN_ROBOTS"}):
        obj = getattr(ds, name)
        yield name, obj
        if isinstance(obj, type):
            for member in sorted(runtime_members(obj) - {"__len__"}):
                yield f"{name}.{member}", getattr(obj, member)


@pytest.mark.parametrize("name,obj", list(api()), ids=[n for n, _ in api()])
def test_help_has_a_text(name, obj):
    assert obj.__doc__ and obj.__doc__.strip(), name


# Names whose help must state the unit of what they take or give.
UNITS = {
    "DexterityMap": "(m)", "DexterityMap.voxel": "(m)", "DexterityMap.centres": "(m)",
    "DexterityMap.query": "(m)", "DexterityMap.to_numpy": "m, world frame", "DexterityMap.to_pandas": "(m)",
    "Plan.path": "(m)", "Plan.length": "(m)", "Plan.cost": "(m)", "Plan.to_numpy": "m, world frame",
    "Trajectory.s": "(m)", "Trajectory.q": "rad", "Trajectory.q_free": "rad", "Trajectory.positions": "(m)",
    "Trajectory.length": "(m)", "Trajectory.max_position_error": "(m)", "Trajectory.max_orientation_error": "(rad)",
    "Trajectory.max_joint_jump": "rad", "Trajectory.to_joint_trajectory": "rad/s",
    "Robot": "radians", "Robot.fk": "m", "Robot.limits": "rad", "Robot.locks": "rad", "Robot.lock": "rad",
    "Robot.expand": "rad", "Robot.ik": "m", "Robot.configurations": "rad", "Robot.measures": "rad",
    "Viewer.html": "metres", "plan": "m", "follow": "m", "view": "m",
}


@pytest.mark.parametrize("name", sorted(UNITS))
def test_help_states_units(name):
    obj = ds
    for part in name.split("."):
        obj = getattr(obj, part)
    assert UNITS[name] in obj.__doc__, f"{name}: {obj.__doc__}"
