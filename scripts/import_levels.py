"""Import floors of the symhyd package, from its intra-package import graph.

Every ``import symhyd.x`` / ``from symhyd.x import y`` (module level or inside a function,
both are dependencies) is an edge; ``from symhyd.x import y`` points at ``symhyd.x.y`` when
that is a module. A package's ``__init__`` is the node ``symhyd.x``. The level of a
module is 1 + the highest level among the modules it imports (a module importing no
other symhyd module is level 1); the package's number of import levels is the maximum.
Cycles are reported (and would make levels undefined). Also prints the module count and
the largest module.

With ``--top-level-only`` only imports executed when the module is imported count
(function bodies and ``if TYPE_CHECKING`` blocks are skipped).

Usage: python scripts/import_levels.py [package_dir] [--top-level-only]   (default: ./symhyd)
"""

from __future__ import annotations

import ast
import sys
from functools import cache
from pathlib import Path


def modules(root: Path) -> dict[str, Path]:
    out = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _import_nodes(tree: ast.Module, top_level_only: bool):
    if not top_level_only:
        yield from ast.walk(tree)
        return
    # Executed at import time: module body, including if/try blocks, not function bodies.
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            continue
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue
        yield node
        todo.extend(ast.iter_child_nodes(node))


def edges(mods: dict[str, Path], top_level_only: bool = False) -> dict[str, set[str]]:
    top = next(iter(mods)).split(".")[0]
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        tree = ast.parse(path.read_text(), str(path))
        for node in _import_nodes(tree, top_level_only):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                # `from pkg import sub` depends on pkg.sub when that is a module, else on pkg.
                subs = [f"{node.module}.{a.name}" for a in node.names]
                targets = [t for t in subs if t in mods]
                if len(targets) < len(subs):
                    targets.append(node.module)
            for t in targets:
                if t.split(".")[0] != top:
                    continue
                while t not in mods:  # symhyd.a.b.attr -> symhyd.a.b
                    t = t.rsplit(".", 1)[0]
                if t != name:
                    graph[name].add(t)
    return graph


def main(argv: list[str]) -> int:
    top_only = "--top-level-only" in argv
    args = [a for a in argv[1:] if not a.startswith("--")]
    root = Path(args[0] if args else "symhyd").resolve()
    mods = modules(root)
    graph = edges(mods, top_only)
    stack: list[str] = []
    cycles = []

    @cache
    def level(m: str) -> int:
        if m in stack:
            cycles.append(stack[stack.index(m) :] + [m])
            return 0
        stack.append(m)
        lv = 1 + max((level(d) for d in graph[m]), default=0)
        stack.pop()
        return lv

    levels = {m: level(m) for m in mods}
    sizes = {m: len(p.read_text().splitlines()) for m, p in mods.items()}
    big = max(sizes, key=sizes.get)
    deepest = max(levels, key=levels.get)
    chain = [deepest]
    while graph[chain[-1]]:
        nxt = max(graph[chain[-1]], key=lambda d: levels[d])
        if nxt in chain:  # only on a cycle
            break
        chain.append(nxt)
    print(f"modules: {len(mods)}")
    print(f"largest module: {big} ({sizes[big]} lines)")
    print(f"modules over 600 lines: {sum(1 for s in sizes.values() if s > 600)}")
    print(f"import cycles: {len(cycles)}" + "".join(f"\n  {' -> '.join(c)}" for c in cycles))
    print(f"longest import chain: {' -> '.join(chain)}")
    print(f"import levels: {max(levels.values())}")
    return 1 if cycles else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
