#!/usr/bin/env python3
"""Lists the import cycles among the modules of each crate, of any length (modules that import
each other through `use crate::`, `use super::`, `use self::` or a child module's name,
counting only code outside test modules), and among sibling folders (a module and everything
under it) where something in each imports something in the next. Prints nothing when there
are none. A reading aid for keeping dependencies one-way, not a compiler: macros and fully
qualified paths in expressions are not followed.

    python3 tools/module_cycles.py            # every crate of the repository

The crates are every folder with a Cargo.toml and a src/ (the workspace's members and the
Python package; not third_party/, whose crate is rapier's own).
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def crates():
    """Every crate folder of the repository but vendored ones, sorted."""
    return sorted(d for d in os.listdir(ROOT)
                  if d not in ("third_party", "target") and os.path.isdir(os.path.join(ROOT, d, "src"))
                  and os.path.exists(os.path.join(ROOT, d, "Cargo.toml")))


def cycles(graph):
    """The strongly connected components of `graph` (node -> successors) with more than one
    node: each is a set of nodes every one of which reaches every other (Tarjan's algorithm)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(component)

    sys.setrecursionlimit(10_000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def modules(src):
    """Module path (tuple) -> file."""
    found = {}
    for root, _, files in os.walk(src):
        for name in files:
            if not name.endswith(".rs"):
                continue
            path = os.path.join(root, name)
            parts = os.path.relpath(path, src)[:-3].split(os.sep)
            if parts[-1] in ("mod", "lib", "main"):
                parts = parts[:-1]
            found[tuple(parts)] = path
    return found


def imports(module, path, mods):
    # The inline test module (at the end of a file) may use anything; declarations of test-only
    # modules elsewhere (`#[cfg(test)] mod fidelity;`) are not imports.
    text = re.split(r"#\[cfg\(test\)\]\s*mod \w+ \{", open(path).read())[0]
    deps = set()
    for base, rest in re.findall(r"\b(crate|super|self)((?:::\w+)+)", text):
        start = {"crate": [], "super": list(module[:-1]), "self": list(module)}[base]
        target = start + [p for p in rest.split("::") if p]
        while target and tuple(target) not in mods:
            target = target[:-1]
        deps.add(tuple(target))
    if module and re.search(r"\bsuper::\{", text):
        deps.add(tuple(module[:-1]))
    for first in re.findall(r"(?m)^\s*(?:pub(?:\([^)]*\))?\s+)?use\s+(\w+)::", text):
        if tuple(list(module) + [first]) in mods:
            deps.add(tuple(list(module) + [first]))
    deps.discard(module)
    return {d for d in deps if d in mods}


def folder_dependencies(deps):
    """Sibling subtree -> the sibling subtrees something in it imports (a module importing a
    module under a sibling of one of its ancestors makes that ancestor depend on the sibling)."""
    folders = {}
    for a, targets in deps.items():
        for b in targets:
            common = 0
            while common < min(len(a), len(b)) and a[common] == b[common]:
                common += 1
            if common == len(a) or common == len(b):
                continue  # an ancestor and its descendant
            folders.setdefault(a[:common + 1], set()).add(b[:common + 1])
            folders.setdefault(b[:common + 1], set())
    return folders


def name(module):
    return "::".join(module) or "crate"


def main():
    found = 0
    for crate in crates():
        mods = modules(os.path.join(ROOT, crate, "src"))
        deps = {m: imports(m, p, mods) for m, p in mods.items()}
        module_cycles = cycles(deps)
        for component in module_cycles:
            found += 1
            print(f"{crate}: {' <-> '.join(name(m) for m in sorted(component))}")
        for component in cycles(folder_dependencies(deps)):
            has_folder = any(any(m[:len(f)] == f and m != f for m in mods) for f in component)
            if has_folder and component not in module_cycles:
                found += 1
                print(f"{crate}: folders {' <-> '.join(name(f) for f in sorted(component))}")
    sys.exit(1 if found else 0)


if __name__ == "__main__":
    main()
