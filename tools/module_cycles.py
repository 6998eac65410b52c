#!/usr/bin/env python3
"""Lists pairs of modules of one crate that import each other (through `use crate::`,
`use super::`, `use self::` or a child module's name), counting only code outside test
modules, and pairs of sibling folders (a module and everything under it) where something in
each imports something in the other. Prints nothing when there are none. A reading aid for
keeping dependencies one-way, not a compiler: macros and fully qualified paths in expressions
are not followed.

    python3 tools/module_cycles.py            # every crate of the workspace
"""
import itertools
import os
import re
import sys

CRATES = ["common", "proto", "cli", "master", "worker", "adapt", "experiments", "tests"]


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


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cycles = 0
    for crate in CRATES:
        src = os.path.join(root, crate, "src")
        if not os.path.isdir(src):
            continue
        mods = modules(src)
        deps = {m: imports(m, p, mods) for m, p in mods.items()}
        for a, b in itertools.combinations(sorted(deps), 2):
            if b in deps[a] and a in deps[b]:
                cycles += 1
                print(f"{crate}: {'::'.join(a) or 'crate'} <-> {'::'.join(b) or 'crate'}")
        folders = folder_dependencies(deps)
        for a, b in itertools.combinations(sorted(folders), 2):
            is_folder = any(m[:len(a)] == a and m != a for m in mods) or \
                any(m[:len(b)] == b and m != b for m in mods)
            pair_reported = b in deps.get(a, set()) and a in deps.get(b, set())
            if is_folder and b in folders[a] and a in folders[b] and not pair_reported:
                cycles += 1
                print(f"{crate}: folder {'::'.join(a)} <-> folder {'::'.join(b)}")
    sys.exit(1 if cycles else 0)


if __name__ == "__main__":
    main()
