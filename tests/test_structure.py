"""The package's layout rules (issue #9), checked on the source tree.

- no module over ``MAX_MODULE_LINES`` lines unless its docstring says why, in a
  paragraph starting ``Why this module is long:``;
- no function over ``MAX_FUNCTION_LINES`` lines (its docstring not counted) in the
  solver path;
- no private name (``_x``) of one module used in another (a line may opt out with a
  ``# private-ok: <reason>`` comment, for a third-party library's documented hook);
- the import graph between the package's modules is a DAG, and no module but the
  command line knows the command line, none but the figure modules imports
  matplotlib or :mod:`piezocrawl.plotting`.

Run as a script (``python tests/test_structure.py``) to list every violation.
"""

from __future__ import annotations

import ast
import pathlib
import sys

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "src" / "piezocrawl"
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
SOLVER_PATH = {
    "solver",
    "equilibrium",
    "_problem",
    "_proposal",
    "_tolerances",
    "_topology",
    "_repair",
    "_search",
    "_rest",
    "_qp",
    "_beam",
}
LONG_REASON = "Why this module is long:"
PLOT_MODULES = {"plotting", "reproduce.figures", "cli"}


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        parts = list(p.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts) or "__init__"] = p
    return out


def _resolve(mod: str, node: ast.ImportFrom, is_pkg: bool) -> str | None:
    """Absolute in-package name of an ``from ... import`` (None when outside)."""
    if node.level == 0:
        if node.module and (node.module == "piezocrawl" or node.module.startswith("piezocrawl.")):
            return node.module[len("piezocrawl") :].lstrip(".") or "__init__"
        return None
    base = mod.split(".") if mod != "__init__" else []
    if not is_pkg:
        base = base[:-1]
    up = node.level - 1
    base = base[: len(base) - up] if up else base
    name = ".".join(base + ([node.module] if node.module else []))
    return name or "__init__"


def _imports(mods: dict[str, pathlib.Path]):
    """{module: {imported in-package module: [line numbers]}} and external imports."""
    graph: dict[str, dict[str, list[int]]] = {}
    external: dict[str, set[str]] = {}
    privates: list[str] = []
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        src = path.read_text()
        lines = src.splitlines()
        tree = ast.parse(src)
        deps: dict[str, list[int]] = {}
        ext: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("piezocrawl"):
                        deps.setdefault(
                            a.name[len("piezocrawl") :].lstrip(".") or "__init__", []
                        ).append(node.lineno)
                    else:
                        ext.add(a.name.split(".")[0])
            elif isinstance(node, ast.ImportFrom):
                target = _resolve(mod, node, is_pkg)
                if target is None:
                    ext.add((node.module or "").split(".")[0])
                    continue
                for a in node.names:
                    sub = f"{target}.{a.name}" if target != "__init__" else a.name
                    dep = sub if sub in mods else target
                    deps.setdefault(dep, []).append(node.lineno)
                    if a.name.startswith("_") and not a.name.startswith("__") and sub not in mods:
                        if "private-ok" not in lines[node.lineno - 1]:
                            privates.append(f"{mod}:{node.lineno} imports {target}.{a.name}")
            elif isinstance(node, ast.Attribute):
                if (
                    node.attr.startswith("_")
                    and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
                    and "private-ok" not in lines[node.lineno - 1]
                ):
                    privates.append(f"{mod}:{node.lineno} uses .{node.attr}")
        deps.pop(mod, None)
        graph[mod] = deps
        external[mod] = ext
    return graph, external, privates


def _cycle(graph) -> list[str] | None:
    """One import cycle as a list of modules, or None (package __init__ files are
    excluded: importing a subpackage runs its __init__, which is not a dependency)."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        colour[m] = 1
        stack.append(m)
        for d in graph.get(m, {}):
            if d == "__init__" or d not in graph:
                continue
            if m.startswith(d + ".") and d in ("reproduce", "cli"):
                continue
            if colour.get(d) == 1:
                return stack[stack.index(d) :] + [d]
            if colour.get(d) is None:
                found = visit(d)
                if found:
                    return found
        stack.pop()
        colour[m] = 2
        return None

    for m in graph:
        if m != "__init__" and colour.get(m) is None:
            found = visit(m)
            if found:
                return found
    return None


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function, signature to end, less its docstring (documentation is
    not the complexity the size rule limits)."""
    length = node.end_lineno - node.lineno + 1
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        if isinstance(body[0].value.value, str):
            length -= body[0].end_lineno - body[0].lineno + 1
    return length


def violations() -> dict[str, list[str]]:
    mods = _modules()
    out: dict[str, list[str]] = {"size": [], "functions": [], "private": [], "graph": []}
    for mod, path in mods.items():
        src = path.read_text()
        tree = ast.parse(src)
        n = len(src.splitlines())
        doc = ast.get_docstring(tree) or ""
        if n > MAX_MODULE_LINES and LONG_REASON not in doc:
            out["size"].append(f"{mod}: {n} lines and no '{LONG_REASON}' in its docstring")
        if mod.split(".")[0] in SOLVER_PATH:
            for node in ast.walk(tree):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    length = _code_lines(node)
                    if length > MAX_FUNCTION_LINES:
                        out["functions"].append(f"{mod}.{node.name}: {length} lines")
    graph, external, privates = _imports(mods)
    out["private"] = privates
    cyc = _cycle(graph)
    if cyc:
        out["graph"].append("import cycle: " + " -> ".join(cyc))
    for mod, deps in graph.items():
        top = mod.split(".")[0]
        for d in deps:
            if d.split(".")[0] == "cli" and top not in ("cli", "__main__"):
                out["graph"].append(f"{mod} imports the command line ({d})")
            if d == "plotting" and mod not in PLOT_MODULES and top != "cli":
                out["graph"].append(f"{mod} imports piezocrawl.plotting")
        if "matplotlib" in external[mod] and mod not in PLOT_MODULES and top != "cli":
            out["graph"].append(f"{mod} imports matplotlib")
    return out


@pytest.mark.parametrize("rule", ["size", "functions", "private", "graph"])
def test_layout_rule(rule):
    found = violations()[rule]
    assert not found, "\n".join(found)


def test_the_named_modules_exist():
    """A renamed solver or plotting module must not drop out of the rules unnoticed."""
    mods = _modules()
    assert SOLVER_PATH <= set(mods), SOLVER_PATH - set(mods)
    assert PLOT_MODULES <= set(mods), PLOT_MODULES - set(mods)


def test_the_checks_can_fail(tmp_path, monkeypatch):
    """Each rule flags a module written to break it (so the checks above can fail)."""
    pkg = tmp_path / "piezocrawl"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""x"""\n')
    (pkg / "a.py").write_text(
        '"""a"""\nfrom .b import _hidden\nimport matplotlib\n' + "x = 1\n" * 401
    )
    (pkg / "b.py").write_text('"""b"""\nfrom . import a\n_hidden = 1\n')
    body = "\n".join(f"    y{i} = {i}" for i in range(61))
    doc = '    """' + "\n" * 80 + '    """'
    (pkg / "solver.py").write_text(
        f'"""s"""\ndef long():\n{body}\n\n\ndef documented():\n{doc}\n    return 1\n'
    )
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", pkg)
    v = violations()
    assert any(s.startswith("a:") for s in v["size"])
    assert any("solver.long" in s for s in v["functions"])
    assert not any("solver.documented" in s for s in v["functions"])
    assert any("b._hidden" in s for s in v["private"])
    assert any("cycle" in s for s in v["graph"]) and any("matplotlib" in s for s in v["graph"])


if __name__ == "__main__":
    bad = violations()
    for rule, found in bad.items():
        for f in found:
            print(f"{rule:9s} {f}")
    sys.exit(1 if any(bad.values()) else 0)
