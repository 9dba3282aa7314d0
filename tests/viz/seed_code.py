"""The seed document's code, cell by cell, with ``pydy`` imports renamed to ``multibody``.

The seed (``tests/data/multidof-holonomic.txt``, a copy of the document the
project grew from, or ``$MULTIBODY_SEED``)
is the text of a rendered notebook: prose paragraphs, code cells and image
placeholders separated by blank lines. A paragraph is code when it parses as
Python and every name it reads is defined (by an earlier cell, by itself or as
a builtin): so ``kdes`` is code but the heading ``Mass and Inertia`` is not.
Numbered list items (``  1. ...``) are prose lines. A ``def`` whose docstring
has blank lines is joined with the paragraphs that complete it.
"""

from __future__ import annotations

import ast
import builtins
import os
import re
from pathlib import Path

SEED = Path(os.environ.get(
    "MULTIBODY_SEED", Path(__file__).resolve().parents[1] / "data" / "multidof-holonomic.txt"))
ANIMATION_HEADING = "Animate with PyDy and pythreejs"


def _parses(text: str) -> bool:
    try:
        ast.parse(text)
    except SyntaxError:
        return False
    return True


def _assigned_names(tree: ast.AST) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.arg):
            names.add(node.arg)
        elif isinstance(node, ast.alias):
            names.add((node.asname or node.name).split(".")[0])
    return names


def code_cells(text: str, defined: set[str] | None = None) -> list[str]:
    """The code cells of the seed text, in order, unchanged.

    ``defined``: names that earlier code (not in ``text``) defined.
    """
    lines = ["" if re.match(r"^\s*\d+[.)]\s", line) else line for line in text.splitlines()
             if not line.strip().endswith(".png")]
    paragraphs = [p.strip("\n") for p in re.split(r"\n\s*\n", "\n".join(lines)) if p.strip()]
    cells: list[str] = []
    defined = set() if defined is None else set(defined)
    i = 0
    while i < len(paragraphs):
        block = paragraphs[i]
        used = 1
        if block.lstrip().startswith(("def ", "class ")) and not _parses(block):
            for j in range(i + 1, min(i + 12, len(paragraphs))):
                candidate = "\n\n".join(paragraphs[i:j + 1])
                if _parses(candidate):
                    block, used = candidate, j + 1 - i
                    break
        i += used
        if not _parses(block):
            continue
        tree = ast.parse(block)
        known = defined | _assigned_names(tree) | set(dir(builtins))
        read = {node.id for node in ast.walk(tree)
                if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load)}
        if read - known or all(isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                               for node in tree.body):
            continue                                   # prose, e.g. "Mass and Inertia"
        cells.append(block)
        defined |= _assigned_names(tree)
    return cells


def renamed(cell: str) -> str:
    """``pydy`` replaced by ``multibody`` in the import statements only."""
    return re.sub(r"^(\s*(?:from|import)\s+)pydy\b", r"\1multibody", cell, flags=re.M)


def seed_cells(animation_only: bool = False) -> list[str]:
    """The seed's code cells with multibody imports (optionally only the animation section)."""
    text = SEED.read_text(encoding="utf-8")
    if not animation_only:
        return [renamed(cell) for cell in code_cells(text)]
    start = text.index(ANIMATION_HEADING)
    defined: set[str] = set()
    for cell in code_cells(text[:start]):
        defined |= _assigned_names(ast.parse(cell))
    return [renamed(cell) for cell in code_cells(text[start:], defined)]


if __name__ == "__main__":
    for number, cell in enumerate(seed_cells()):
        print(f"# --- cell {number}\n{cell}")
