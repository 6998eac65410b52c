#!/usr/bin/env python3
"""The Python package's API reference, docs/python-api.md, generated from its type stub
(python/gaitmap/_gaitmap.pyi) and python/gaitmap/__init__.py: every public class, function,
method, property and constant with its signature and docstring, in the stub's order. The stub
is where the package's docstrings live (pytest checks that it names what the module has).

    python3 tools/python_api.py write    # rewrites docs/python-api.md
    python3 tools/python_api.py check    # exits 1 if docs/python-api.md is not what the stub gives

Standard library only (the stub is read with ast, not imported).
"""

import argparse
import ast
import os
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
STUB = os.path.join(ROOT, "python", "gaitmap", "_gaitmap.pyi")
INIT = os.path.join(ROOT, "python", "gaitmap", "__init__.py")
PAGE = os.path.join(ROOT, "docs", "python-api.md")


def signature(fn):
    """`name(args) -> returns` as the stub writes it, without `self`."""
    args = ast.unparse(fn.args)
    args = args[len("self"):].lstrip(", ") if args.startswith("self") else args
    returns = f" -> {ast.unparse(fn.returns)}" if fn.returns else ""
    return f"{fn.name}({args}){returns}"


def doc(node):
    text = ast.get_docstring(node)
    return text.replace("\n", " ") if text else ""


def is_property(fn):
    return any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)


def members(cls):
    """The public methods, properties and attributes of a stub class, with their docstrings
    (an attribute's is the string just after it)."""
    out, body = [], cls.body
    for i, node in enumerate(body):
        if isinstance(node, ast.FunctionDef) and (not node.name.startswith("_") or node.name == "__init__"):
            kind = "property" if is_property(node) else "method"
            shown = node.name if kind == "property" else signature(node)
            out.append((kind, shown, doc(node)))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            following = body[i + 1] if i + 1 < len(body) else None
            text = (following.value.value if isinstance(following, ast.Expr)
                    and isinstance(following.value, ast.Constant) else "")
            out.append(("attribute", f"{node.target.id}: {ast.unparse(node.annotation)}",
                        " ".join(str(text).split())))
    return out


def constants(tree):
    """Module-level constants of __init__.py with the docstring after each."""
    out = []
    for i, node in enumerate(tree.body):
        if isinstance(node, ast.Assign) and all(isinstance(t, ast.Name) and t.id.isupper() for t in node.targets):
            following = tree.body[i + 1] if i + 1 < len(tree.body) else None
            text = (following.value.value if isinstance(following, ast.Expr)
                    and isinstance(following.value, ast.Constant) else "")
            out.append((node.targets[0].id, ast.unparse(node.value), " ".join(str(text).split())))
    return out


def page():
    with open(STUB, encoding="utf-8") as f:
        stub = ast.parse(f.read())
    with open(INIT, encoding="utf-8") as f:
        init = ast.parse(f.read())
    lines = [
        "# The Python package's API",
        "",
        "Every public name of `gaitmap`, generated from its type stub by `python3 tools/python_api.py"
        " write` (CI checks it is current); how to use them together is in [the Python package]"
        "(python.md).",
        "",
        "## Constants",
        "",
    ]
    for name, value, text in constants(init):
        lines.append(f"* `gaitmap.{name} = {value}`: {text}")
    # The compiled module's functions (in the stub), then the package's own (in __init__.py).
    functions = [n for tree in (stub, init) for n in tree.body
                 if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")]
    classes = [n for n in stub.body if isinstance(n, ast.ClassDef) and not n.name.startswith("_")]
    lines += ["", "## Functions", ""]
    for fn in functions:
        lines += [f"### `gaitmap.{signature(fn)}`", "", doc(fn), ""]
    lines += ["## Classes", ""]
    for cls in classes:
        bases = ", ".join(ast.unparse(b) for b in cls.bases)
        lines += [f"### `gaitmap.{cls.name}`" + (f" ({bases})" if bases else ""), ""]
        if doc(cls):
            lines += [doc(cls), ""]
        for kind, shown, text in members(cls):
            lines.append(f"* {kind} `{shown}`" + (f": {text}" if text else ""))
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("action", choices=["write", "check"])
    args = ap.parse_args()
    text = page()
    if args.action == "write":
        with open(PAGE + ".tmp", "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(PAGE + ".tmp", PAGE)
        print(f"wrote {os.path.relpath(PAGE, ROOT)}")
        return
    with open(PAGE, encoding="utf-8") as f:
        if f.read() != text:
            sys.exit("docs/python-api.md is not what the stub gives: run python3 tools/python_api.py write")


if __name__ == "__main__":
    main()
