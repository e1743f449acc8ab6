"""The code stays in named parts a reader can hold: no function in nlrom/ longer than
:data:`MAX_LINES` lines (its signature, docstring and body) and none with more than
:data:`MAX_PARAMETERS` parameters (``self`` and ``cls`` not counted; a NamedTuple of arrays,
as the stepper's kernels take, is one). Over either, split the function along what it does or
group the inputs that travel together."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 120
MAX_PARAMETERS = 12


def _functions(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _parameters(node) -> int:
    args = node.args
    names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
    names += [a.arg for a in (args.vararg, args.kwarg) if a is not None]
    return len(names) - (1 if names[:1] in (["self"], ["cls"]) else 0)


def _offenders(source: str, name: str) -> list[str]:
    found = []
    for node in _functions(ast.parse(source)):
        lines = node.end_lineno - node.lineno + 1
        if lines > MAX_LINES:
            found.append(f"{name}:{node.lineno} {node.name}: {lines} lines (at most {MAX_LINES})")
        if _parameters(node) > MAX_PARAMETERS:
            found.append(f"{name}:{node.lineno} {node.name}: {_parameters(node)} parameters (at most {MAX_PARAMETERS})")
    return found


def test_no_function_in_nlrom_is_too_long_or_takes_too_many_parameters():
    found = []
    for path in sorted((ROOT / "nlrom").rglob("*.py")):
        found += _offenders(path.read_text(), str(path.relative_to(ROOT)))
    assert not found, "\n".join(found)


def test_the_check_catches_a_long_function_and_a_wide_signature():
    long_body = "def long():\n" + "    x = 1\n" * MAX_LINES
    wide = "def wide(" + ", ".join(f"a{i}" for i in range(MAX_PARAMETERS + 1)) + "):\n    pass\n"
    method = "class C:\n    def m(self, " + ", ".join(f"a{i}" for i in range(MAX_PARAMETERS)) + "):\n        pass\n"
    assert len(_offenders(long_body, "x")) == 1
    assert len(_offenders(wide, "x")) == 1
    assert _offenders(method, "x") == []  # self is not counted
