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
    assert [ln.split()[0] for ln in lines] == list(conditions.names())
    for ln, c in zip(lines, conditions.REGISTRY.values(), strict=True):
        assert ln.endswith(c.description)
    braid = [c for c in conditions.REGISTRY.values() if c.junction_type is None]
    assert [c.name for c in braid] == ["C1", "C2", "C3", "C4", "C5", "C6"]
    assert [c.name for c in braid if c.paper] == ["C1", "C2", "C3", "C4", "C5"]
    assert all(c.description.startswith("braid") for c in braid)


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
