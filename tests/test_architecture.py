"""The layout rules of ARCHITECTURE.md, checked on the source (issue 17).

- The import graph of ``analysis/`` has no cycle, counting imports inside functions.
- No module is over 800 lines, except the numba kernel files (1200).
- No function is over 150 lines, except the numba kernels (200).
- One atomic JSON writer: ``analysis.io.write_json_atomic``; no ``tempfile.mkstemp`` (0600 files).
- The Snakefile includes its rule files by an explicit list, and every rule file is included.
- No private name (``_x``) is imported from another module of ``analysis/``.
- No cell imports a study; a study imports another study's modules only if listed in its ``FACES``.
- ARCHITECTURE.md's module index names every module of ``analysis/``.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "analysis"

MODULE_LINES, KERNEL_MODULE_LINES = 800, 1200
FUNCTION_LINES, KERNEL_FUNCTION_LINES = 150, 200


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PKG.rglob("*.py")):
        parts = list(f.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _is_kernel_file(path: Path) -> bool:
    """A numba kernel file: one that jit-compiles functions."""
    text = path.read_text()
    return "numba" in text and re.search(r"@(numba\.)?n?jit", text) is not None


def _is_jitted(fn: ast.AST) -> bool:
    for d in getattr(fn, "decorator_list", []):
        src = ast.unparse(d)
        if re.search(r"\bn?jit\b", src):
            return True
    return False


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """module -> the analysis modules it imports anywhere (module level or inside functions)."""
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        deps = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.split(".")[0] == "analysis")
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target.split(".")[0] != "analysis":
                    continue
                for a in node.names:
                    cand = f"{target}.{a.name}"
                    deps.add(cand if cand in modules else target)
        graph[name] = {d for d in deps if d in modules and d != name}
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    state, stack, cycles = {}, [], []

    def visit(u):
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                cycles.append(stack[stack.index(v):] + [v])
            elif v not in state:
                visit(v)
        stack.pop()
        state[u] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    return cycles


def test_cycle_finder_finds_a_planted_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(graph) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_import_graph_sees_function_level_imports(tmp_path):
    pkg = tmp_path / "analysis"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "x.py").write_text("def f():\n    from .y import g\n    return g\n")
    (pkg / "y.py").write_text("from . import x\n")
    mods = {"analysis": pkg / "__init__.py", "analysis.x": pkg / "x.py", "analysis.y": pkg / "y.py"}
    graph = import_graph(mods)
    assert graph["analysis.x"] == {"analysis.y"} and graph["analysis.y"] == {"analysis.x"}
    assert find_cycles(graph)


def test_no_import_cycle_in_analysis():
    cycles = find_cycles(import_graph(_modules()))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


@pytest.mark.parametrize("name", sorted(_modules()))
def test_module_size(name):
    path = _modules()[name]
    limit = KERNEL_MODULE_LINES if _is_kernel_file(path) else MODULE_LINES
    n = len(path.read_text().splitlines())
    assert n <= limit, f"{path.relative_to(ROOT)} has {n} lines (limit {limit})"


def test_function_sizes():
    bad = []
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                limit = KERNEL_FUNCTION_LINES if _is_jitted(node) else FUNCTION_LINES
                if n > limit:
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} > {limit})")
    assert not bad, "functions over the limit:\n  " + "\n  ".join(bad)


def test_one_atomic_json_writer_and_no_mkstemp():
    defs, mkstemp = [], []
    for path in list(PKG.rglob("*.py")) + list((ROOT / "workflow" / "scripts").glob("*.py")):
        text = path.read_text()
        defs += [f"{path.relative_to(ROOT)}" for _ in re.findall(r"^\s*def write_json_atomic\b", text, re.M)]
        if re.search(r"\bmkstemp\(", text):
            mkstemp.append(str(path.relative_to(ROOT)))
    assert defs == ["analysis/io.py"], defs
    assert not mkstemp, f"tempfile.mkstemp creates 0600 files: {mkstemp}"


def test_snakefile_includes_every_rule_file_explicitly():
    text = (ROOT / "Snakefile").read_text()
    assert "glob(" not in text, "the Snakefile includes rules by glob"
    included = re.findall(r'^include:\s*"([^"]+)"', text, re.M)
    on_disk = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "workflow" / "rules").glob("*.smk"))
    assert sorted(included) == on_disk
    assert included[0] == "workflow/rules/common.smk"


# --------------------------------------------------------------------------- import rules (issue 37)

#: private names that still cross a module, each with the change that removes it (the test fails
#: when an entry is no longer needed, so the list only shrinks)
PENDING_PRIVATE: set[tuple[str, str]] = set()


def private_imports(modules: dict[str, Path]) -> set[tuple[str, str]]:
    """(module, name) for every private name (``_x``, not dunder) one analysis module takes from
    another: ``from m import _x`` and ``m._x`` on a module bound by an import."""
    out = set()
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target.split(".")[0] != "analysis":
                    continue
                for a in node.names:
                    full = f"{target}.{a.name}"
                    if full in modules:
                        aliases[a.asname or a.name] = full
                    elif a.name.startswith("_") and not a.name.startswith("__"):
                        out.add((name, full))
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.split(".")[0] == "analysis":
                        aliases[a.asname or a.name] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                out.add((name, f"{aliases[node.value.id]}.{node.attr}"))
    return {(m, n) for m, n in out if n.rsplit(".", 1)[0] != m}


def _faces(modules: dict[str, Path], study: str) -> tuple[str, ...]:
    """The modules a study lists in its ``FACES`` (what other studies may import)."""
    path = modules.get(study)
    if path is None:
        return ()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "FACES" for t in node.targets):
            return tuple(ast.literal_eval(node.value))
    return ()


def layer_violations(modules: dict[str, Path]) -> list[str]:
    """A cell importing a study, or a study importing another study's module not in its FACES."""
    graph, bad = import_graph(modules), []
    for name, deps in sorted(graph.items()):
        for d in sorted(deps):
            if name.startswith("analysis.cells.") and d.startswith("analysis.studies."):
                bad.append(f"{name} (a cell) imports the study module {d}")
            if name.startswith("analysis.studies.") and d.startswith("analysis.studies."):
                mine, theirs = name.split(".")[2], d.split(".")[2]
                if mine == theirs or d == f"analysis.studies.{theirs}":
                    continue
                if d.split(".")[3] not in _faces(modules, f"analysis.studies.{theirs}"):
                    bad.append(f"{name} imports {d}, not among the FACES of analysis.studies.{theirs}")
    return bad


def _tree(tmp_path, files: dict[str, str]) -> dict[str, Path]:
    mods = {}
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
        parts = list(Path(rel).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = p
    return mods


def test_import_rule_checkers_find_planted_faults(tmp_path):
    mods = _tree(tmp_path, {
        "analysis/__init__.py": "", "analysis/a.py": "def _h(): pass\n",
        "analysis/b.py": "from .a import _h\nfrom . import a as A\nx = A._h\n",
        "analysis/cells/__init__.py": "", "analysis/cells/c.py": "from analysis.studies.s1 import plan\n",
        "analysis/studies/__init__.py": "",
        "analysis/studies/s1/__init__.py": "FACES = ('plan',)\n", "analysis/studies/s1/plan.py": "",
        "analysis/studies/s1/own.py": "def _p(): pass\n",
        "analysis/studies/s2/__init__.py": "",
        "analysis/studies/s2/plan.py": "from analysis.studies.s1 import plan, own\nfrom ..s1.own import _p\n",
    })
    assert private_imports(mods) == {("analysis.b", "analysis.a._h"),
                                     ("analysis.studies.s2.plan", "analysis.studies.s1.own._p")}
    bad = layer_violations(mods)
    assert len(bad) == 2 and "analysis.cells.c (a cell)" in bad[0] and "analysis.studies.s1.own" in bad[1]


def test_no_private_name_crosses_a_module():
    found = private_imports(_modules())
    new = sorted(found - PENDING_PRIVATE)
    assert not new, "private names imported from another module:\n  " + "\n  ".join(f"{m}: {n}" for m, n in new)
    stale = sorted(PENDING_PRIVATE - found)
    assert not stale, f"no longer needed in PENDING_PRIVATE (remove them): {stale}"


def test_no_cell_imports_a_study_and_no_study_another_studys_internals():
    bad = layer_violations(_modules())
    assert not bad, "\n  ".join(["layer rules broken:"] + bad)


def test_architecture_doc_describes_every_module():
    """Every module of analysis/ (``analysis/<path>.py``, a package as ``analysis/<path>/``) is named
    in ARCHITECTURE.md's module index."""
    doc = (ROOT / "ARCHITECTURE.md").read_text()
    missing = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if path.name == "__main__.py":
            continue
        key = f"{rel.parent}/" if path.name == "__init__.py" else str(rel)
        if not re.search(re.escape(key) + r"(?![\w/])" if key.endswith(".py") else re.escape(key), doc):
            missing.append(key)
    assert not missing, "ARCHITECTURE.md does not describe: " + ", ".join(missing)


def test_mutmut_table_names_files_that_exist():
    """[tool.mutmut] in pyproject.toml: every path to mutate and every test file it selects exists."""
    import tomllib

    table = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    stale = [p for p in table["only_mutate"] if not list(ROOT.glob(p))]
    stale += [p for p in table["pytest_add_cli_args_test_selection"] if not (ROOT / p).is_file()]
    assert not stale, f"[tool.mutmut] names paths that do not exist: {stale}"


def test_workflow_uses_no_private_snakemake_attribute_and_never_mutates_config():
    """No ``workflow._x`` in the rule files or the Snakefile (private Snakemake API), and the config
    is never changed in place (``config.update``, ``config[k] = ...``): the resolved one is a new dict."""
    files = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
    bad = [f"{f.relative_to(ROOT)}:{i}" for f in files
           for i, line in enumerate(f.read_text().splitlines(), 1)
           if re.search(r"\bworkflow\._[a-z]", line.split("#", 1)[0])]
    assert not bad, f"private Snakemake attributes used: {bad}"
    mutated = [f"{f.relative_to(ROOT)}:{i}" for f in files
               for i, line in enumerate(f.read_text().splitlines(), 1)
               if re.search(r"\bconfig(\[[^]]+\])*\s*(\[[^]]+\]\s*=[^=]|\.(clear|update|pop|setdefault|popitem)\()",
                            line.split("#", 1)[0])]
    assert not mutated, f"the config is mutated in place: {mutated}"
