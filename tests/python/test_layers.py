# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's layers, read from its source (no bpy needed): no import
cycle anywhere in addon/skinkit, imports pointing down the layers only,
features independent of each other, and no import inside a function unless
a comment beside it gives the reason (docs/ARCHITECTURE.md)."""

import ast
import os

PACKAGE = os.path.join(os.path.dirname(__file__), "..", "..", "addon", "skinkit")

# Top to bottom; a module may import its own layer and the layers below it.
LAYERS = [
    "skinkit.blender.ui",
    "skinkit.blender.features",
    "skinkit.blender.deformer",
    "skinkit.blender.data",
    "skinkit.blender.compat",
    "skinkit.blender.errors",
    "skinkit.blender.subpanel",
    "skinkit.core",
    "skinkit.native",
]


def _modules():
    """{module name: path} of every .py file of the package."""
    root = os.path.abspath(PACKAGE)
    found = {}
    for folder, _, files in os.walk(root):
        for f in files:
            if not f.endswith(".py"):
                continue
            rel = os.path.relpath(os.path.join(folder, f), os.path.dirname(root))[:-3]
            parts = rel.split(os.sep)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = os.path.join(folder, f)
    return found


def _imports(name, path, modules):
    """[(imported module, line, inside a function, has a comment)] of one module."""
    source = open(path, encoding="utf-8").read()
    lines = source.splitlines()
    tree = ast.parse(source)
    package = name if path.endswith("__init__.py") else name.rpartition(".")[0]
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            nested = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            targets = []
            if isinstance(child, ast.Import):
                targets = [a.name for a in child.names]
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - (child.level - 1)]
                    prefix = ".".join(base + ([child.module] if child.module else []))
                else:
                    prefix = child.module or ""
                targets = [prefix + "." + a.name if prefix + "." + a.name in modules else prefix
                           for a in child.names]
            for target in targets:
                if target.split(".")[0] == "skinkit":
                    while target not in modules and "." in target:
                        target = target.rpartition(".")[0]
                line = child.lineno
                text = " ".join(lines[max(0, line - 2):line])
                found.append((target, line, in_function, "#" in text))
            visit(child, nested)

    visit(tree, False)
    return found


def _graph():
    modules = _modules()
    return modules, {name: _imports(name, path, modules) for name, path in modules.items()}


def _layer(module):
    for i, prefix in enumerate(LAYERS):
        if module == prefix or module.startswith(prefix + "."):
            return i
    return None


def _feature(module):
    parts = module.split(".")
    return parts[3] if len(parts) > 3 and parts[2] == "features" else None


def test_the_walk_sees_the_package():
    modules, graph = _graph()
    # A walk that found nothing would pass every check below.
    assert "skinkit.blender.deformer.live" in modules and "skinkit.core.skin" in modules
    assert any(t == "skinkit.blender.deformer.hooks" for t, *_ in graph["skinkit.blender.deformer.live"])


def test_no_import_cycle():
    modules, graph = _graph()
    edges = {m: sorted({t for t, *_ in imps if t in modules and t != m
                        and not m.startswith(t + ".")})  # a package's own parent is loaded first
             for m, imps in graph.items()}
    state, stack, cycles = {}, [], []

    def walk(m):
        state[m] = 1
        stack.append(m)
        for t in edges[m]:
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                walk(t)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            walk(m)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_imports_point_down_the_layers():
    _, graph = _graph()
    wrong = []
    for m, imps in graph.items():
        lm = _layer(m)
        for t, line, _, _ in imps:
            lt = _layer(t)
            if lm is None or lt is None:
                continue
            if lt < lm:
                wrong.append("%s:%d imports %s (a layer above)" % (m, line, t))
            fm, ft = _feature(m), _feature(t)
            if fm and ft and fm != ft:
                wrong.append("%s:%d imports another feature, %s" % (m, line, t))
    assert not wrong, "\n".join(wrong)


def test_no_bpy_below_the_blender_package():
    _, graph = _graph()
    wrong = ["%s:%d imports %s" % (m, line, t) for m, imps in graph.items()
             if m.startswith(("skinkit.core", "skinkit.native"))
             for t, line, _, _ in imps if t.split(".")[0] in ("bpy", "mathutils", "gpu")]
    assert not wrong, "\n".join(wrong)


def test_function_level_imports_say_why():
    _, graph = _graph()
    silent = ["%s:%d imports %s inside a function" % (m, line, t) for m, imps in graph.items()
              for t, line, in_function, commented in imps if in_function and not commented]
    assert not silent, "\n".join(silent)
