"""The layering the design notes promise, checked on the source: the controller
never imports SUMO, one module talks to libsumo/traci, no private name crosses a
module boundary, and conditions come from one registry."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(
    p for d in ("braid_controller", "sumo_net", "tools") for p in (ROOT / d).rglob("*.py")
)


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    """(module, imported names) of every import statement in a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            out.append(("." * node.level + (node.module or ""), [a.name for a in node.names]))
    return out


def test_braid_controller_never_imports_sumo():
    for p in (ROOT / "braid_controller").rglob("*.py"):
        for mod, _ in _imports(p):
            top = mod.split(".")[0]
            assert top not in ("sumo", "libsumo", "traci", "sumolib", "sumo_net"), (p, mod)


def test_only_the_session_talks_to_libsumo_or_traci():
    for p in (ROOT / "sumo_net").rglob("*.py"):
        mods = {m.split(".")[0] for m, _ in _imports(p)}
        if p.name != "session.py":
            assert not mods & {"libsumo", "traci"}, p


def test_no_private_names_cross_modules():
    for p in SOURCES:
        for mod, names in _imports(p):
            private = [n for n in names if n.startswith("_")]
            assert not private, f"{p.relative_to(ROOT)} imports {private} from {mod}"
            parts = [x for x in mod.strip(".").split(".") if x and x != "__future__"]
            assert not any(x.startswith("_") for x in parts), (p, mod)


def test_conditions_command_lists_every_registered_condition(capsys):
    from sumo_net.study import cli, conditions

    assert cli.main(["conditions"]) == 0
    lines = capsys.readouterr().out.splitlines()
    listed = [ln.split()[0] for ln in lines if ln.startswith("  ")]
    assert sorted(listed) == sorted(conditions.names())
    # the recommended driver is listed first, under its own heading
    assert lines[0].startswith("Recommended") and listed[0] == "braid"
    for c in conditions.REGISTRY.values():
        (ln,) = [ln for ln in lines if ln.split()[:1] == [c.name]]
        assert c.description in ln
    braid = [c for c in conditions.REGISTRY.values() if c.junction_type is None]
    names = ["braid", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9", "C10", "C11", "C12"]
    assert [c.name for c in braid] == names
    assert [c.name for c in braid if c.paper] == ["C1", "C2", "C3", "C4", "C5"]
    assert [c.kind for c in braid] == ["braid"] * len(names)
    assert {c.kind for c in conditions.REGISTRY.values() if c.junction_type} == {"sumo"}
    assert conditions.paper_braid_names() == ("C1", "C2", "C3", "C4", "C5")
    # exactly one condition is the one recommended for real traffic, not a paper one,
    # and it is what a scenario runs when it names none
    marked = [c for c in conditions.REGISTRY.values() if c.recommended]
    assert [c.name for c in marked] == ["braid"] and marked[0].kind == "braid"
    assert not marked[0].paper and marked[0].version.startswith("braid-")
    assert conditions.DEFAULT == "braid"


def test_the_study_layer_names_no_condition_but_through_the_registry():
    """Condition names appear in the code only where conditions are defined
    (the recipes, the history, the catalogue and the registry); the report, the
    command line, the scenario reader and the tools ask the registry."""
    import re

    allowed = {
        "braid_controller/recipes.py",
        "braid_controller/catalogue.py",
        "braid_controller/history/__init__.py",
        "sumo_net/study/conditions.py",
        "tools/why_c4.py",
    }
    for p in SOURCES:
        rel = str(p.relative_to(ROOT))
        if rel in allowed:
            continue
        code = "\n".join(
            ln for ln in p.read_text().splitlines() if not ln.lstrip().startswith(("#", '"'))
        )
        tree = ast.parse(p.read_text())
        parts = {id(v) for n in ast.walk(tree) if isinstance(n, ast.JoinedStr) for v in n.values}
        strings = [
            n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and id(n) not in parts
        ]
        named = [s for s in strings if isinstance(s, str) and re.fullmatch(r"C\d|SUMO-[a-z_]+", s)]
        assert not named, f"{rel} names conditions {named}"
        assert 'startswith("SUMO' not in code, rel


@pytest.mark.slow
def test_a_new_condition_is_one_registry_entry(tmp_path):
    """Registered once, a condition is accepted by scenario files and the command
    line, runs, and is ordered and described by the report."""
    from braid_controller.observation import ConstantSpeed
    from sumo_net.study import cli, conditions

    conditions.register(
        conditions.Condition(
            "T-constant", "a test condition: constant speed", lambda c: ConstantSpeed(c.v_high)
        )
    )
    try:
        smoke = ROOT / "scenarios" / "smoke.toml"
        sc = tmp_path / "t.toml"
        sc.write_text(smoke.read_text().replace('condition = "C2"', 'condition = "T-constant"'))
        out = tmp_path / "out"
        args = ["sweep", str(sc), "--conditions", "T-constant,C1", "--jobs", "1"]
        assert cli.main([*args, "--quiet", "--out", str(out)]) == 0
        assert cli.main(["report", str(out)]) == 0
        text = (out / "summary.md").read_text()
        assert text.index("| C1 |") < text.index("| T-constant |")
        assert "- T-constant: a test condition: constant speed" in text
    finally:
        del conditions.REGISTRY["T-constant"]


def test_no_private_attributes_read_across_modules():
    """``obj._name`` only where the module itself defines ``_name`` on its objects
    (e.g. a class reading another instance of itself)."""
    for p in [*SOURCES, *sorted((ROOT / "tests").rglob("*.py"))]:
        tree = ast.parse(p.read_text())
        own = {
            n.attr
            for n in ast.walk(tree)
            if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store)
        }
        for n in ast.walk(tree):
            if not (isinstance(n, ast.Attribute) and n.attr.startswith("_")):
                continue
            if n.attr.startswith("__") or n.attr in own:
                continue
            if isinstance(n.value, ast.Name) and n.value.id in ("self", "cls"):
                continue
            raise AssertionError(f"{p.relative_to(ROOT)}:{n.lineno} reads {ast.unparse(n)}")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _project_imports(path: Path) -> set[str]:
    """The project modules a file imports at module level, type-only imports
    (``if TYPE_CHECKING:`` blocks) included: a circle through them is still two
    modules that need each other. Imports inside functions are left out."""
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = set()
    body = ast.parse(path.read_text()).body
    nodes = [*body, *(n for b in body if isinstance(b, ast.If) for n in b.body)]
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            names = [f"{mod}.{a.name}" for a in node.names]
            out.update(n for n in (mod, *names) if n.split(".")[0] in PACKAGES)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] in PACKAGES)
    return out


PACKAGES = ("braid_controller", "sumo_net")


def test_no_import_cycles_between_modules():
    files = [p for d in PACKAGES for p in (ROOT / d).rglob("*.py")]
    mods = {_module_name(p): p for p in files}
    graph = {
        m: {x for x in _project_imports(p) if x in mods and x != m and not m.startswith(x + ".")}
        for m, p in mods.items()
    }
    state: dict[str, int] = {}

    def visit(m: str, trail: list[str]) -> None:
        state[m] = 1
        for x in sorted(graph[m]):
            if state.get(x) == 1:
                cycle = [*trail[trail.index(x) :], x] if x in trail else [m, x]
                raise AssertionError(f"import cycle: {' -> '.join(cycle)}")
            if x not in state:
                visit(x, [*trail, x])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


#: The house rules of the packages: functions short enough to read at once, and
#: keyword-only data beyond a few positional parameters.
MAX_LINES, MAX_POSITIONAL = 60, 6


def test_functions_are_short_and_take_few_positional_parameters():
    bad = []
    for d in PACKAGES:
        for p in sorted((ROOT / d).rglob("*.py")):
            for n in ast.walk(ast.parse(p.read_text())):
                if not isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef):
                    continue
                lines = n.end_lineno - n.lineno + 1
                pos = [a for a in n.args.posonlyargs + n.args.args if a.arg not in ("self", "cls")]
                if lines > MAX_LINES or len(pos) > MAX_POSITIONAL:
                    where = f"{p.relative_to(ROOT)}:{n.lineno} {n.name}"
                    bad.append(f"{where}: {lines} lines, {len(pos)} positional")
    assert not bad, "\n".join(bad)

