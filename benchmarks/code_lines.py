"""The size of the code in ``src/`` as the house rules count it: lines that are neither blank,
comments nor docstrings, per package and in all; the modules over 400 lines; the modules
directly in ``src/novelty_pursuit/`` besides ``__init__.py``. ``--functions FILE...`` gives each
top-level function's and class's count, to weigh what a feature costs.

    python benchmarks/code_lines.py [--src src] [--functions src/novelty_pursuit/cli/commands.py]
"""

from __future__ import annotations

import argparse
import ast
import io
import tokenize
from collections import Counter
from pathlib import Path

SKIPPED = (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER)


def code_lines(source: str) -> set[int]:
    """The numbers of the lines that hold code: a token other than a comment, outside docstrings."""
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                    and isinstance(first.value.value, str):
                docstrings.update(range(first.lineno, first.end_lineno + 1))
    lines = set()
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type not in SKIPPED:
            lines.update(n for n in range(token.start[0], token.end[0] + 1) if n not in docstrings)
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--src", default="src", help="the source root (default: src)")
    parser.add_argument("--functions", nargs="+", metavar="FILE", help="per top-level function and class")
    args = parser.parse_args()
    if args.functions:
        for path in args.functions:
            source = Path(path).read_text()
            lines = code_lines(source)
            for node in ast.parse(source).body:
                if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                    n = sum(node.lineno <= line <= node.end_lineno for line in lines)
                    print(f"{n:5d}  {Path(path).name}:{node.name}")
        return
    root = Path(args.src) / "novelty_pursuit"
    per_package, over = Counter(), []
    for path in sorted(root.rglob("*.py")):
        n = len(code_lines(path.read_text()))
        part = path.relative_to(root).parts
        per_package[part[0] if len(part) > 1 else "(top level)"] += n
        if len(path.read_text().splitlines()) > 400:
            over.append(str(path))
    for package, n in per_package.most_common():
        print(f"{n:6d}  {package}")
    print(f"{sum(per_package.values()):6d}  code lines in all")
    top = [p.name for p in root.glob("*.py") if p.name != "__init__.py"]
    print(f"modules over 400 lines: {', '.join(over) or 'none'}")
    print(f"top-level modules besides __init__.py: {len(top)} ({', '.join(sorted(top))})")


if __name__ == "__main__":
    main()
