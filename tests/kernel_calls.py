"""Calls of numba kernels that would compile a kernel once more, found in the source.

numba compiles a kernel once per tuple of argument types, and a call from another kernel
types some arguments by their value rather than as the ``int64``/``bool`` a Python caller
passes:

- a literal (``f(x, 0)``, ``f(x, False)``) or a module constant set to one
  (``f(x, LIMIT)``) is ``Literal[int](0)``, ``Literal[bool](False)``: a kernel called with
  ``False`` here and with a ``bool`` there is compiled twice, and a literal ``True`` and
  ``False`` at two calls are two types as well;
- a variable first set to a literal (``k = 0`` before a loop that counts it up) is typed
  ``Literal[int](0)`` first: numba compiles the callee for it, then again for ``int64``
  once the loop has unified the two (and keeps both);
- an argument left to its default is typed ``omitted(default=...)``, from Python too.

``np.int64(0)``, ``np.bool_(False)`` (or ``bool(False)``) are typed ``int64`` and ``bool``.
Kernels declared ``inline="always"`` are exempt (numba inlines them into their callers'
IR, so they are never compiled apart). This check reads the source, not types: it does
not see an array of another layout (read-only, non-contiguous) handed from Python, which
the tests of the callers check."""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the packages whose kernels are checked, and the folders whose calls of them are
KERNEL_PACKAGES = ("planning", "flightsim", "telemetry")
CALLERS = (*KERNEL_PACKAGES, "tether", "tests", "benchmarks")


@dataclass(frozen=True)
class Kernel:
    """An ``@njit`` function: ``params`` positional parameters, the last ``defaults`` of
    them with defaults; ``inline``: declared ``inline="always"``."""

    name: str
    params: int
    defaults: int
    inline: bool


def sources(folders: tuple[str, ...]) -> dict[str, str]:
    """The Python files under ``folders`` of the repository: ``{module name: text}``."""
    out = {}
    for d in folders:
        for p in sorted((ROOT / d).rglob("*.py")):
            out[".".join(p.relative_to(ROOT).with_suffix("").parts)] = p.read_text()
    return out


def _njit(d: ast.expr) -> bool:
    f = d.func if isinstance(d, ast.Call) else d
    return (isinstance(f, ast.Name) and f.id == "njit") or (
        isinstance(f, ast.Attribute) and f.attr == "njit"
    )


def _is_kernel(fn: ast.AST) -> bool:
    return isinstance(fn, ast.FunctionDef) and any(_njit(d) for d in fn.decorator_list)


def _inline(fn: ast.FunctionDef) -> bool:
    return any(
        isinstance(d, ast.Call)
        and any(
            k.arg == "inline" and isinstance(k.value, ast.Constant) and k.value.value == "always"
            for k in d.keywords
        )
        for d in fn.decorator_list
        if _njit(d)
    )


def _literal(node: ast.expr | None) -> bool:
    """An int or bool constant (``-1`` too), or an operation on two (``1 << 22``)."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        node = node.operand
    if isinstance(node, ast.BinOp):
        return _literal(node.left) and _literal(node.right)
    return isinstance(node, ast.Constant) and type(node.value) in (int, bool)


def _parse(modules: Mapping[str, str]) -> dict[str, ast.Module]:
    return {m: ast.parse(text) for m, text in modules.items()}


def kernels(trees: Mapping[str, ast.Module]) -> dict[tuple[str, str], Kernel]:
    """Each module's top-level kernels, by ``(module, name)``."""
    return {
        (mod, n.name): Kernel(n.name, len(n.args.args), len(n.args.defaults), _inline(n))
        for mod, tree in trees.items()
        for n in tree.body
        if isinstance(n, ast.FunctionDef) and _is_kernel(n)
    }


def literal_constants(trees: Mapping[str, ast.Module]) -> set[tuple[str, str]]:
    """The module-level names set to an int or bool literal, by ``(module, name)``."""
    out = set()
    for mod, tree in trees.items():
        for n in tree.body:
            if isinstance(n, ast.Assign) and _literal(n.value):
                out |= {(mod, t.id) for t in n.targets if isinstance(t, ast.Name)}
            elif (
                isinstance(n, ast.AnnAssign)
                and isinstance(n.target, ast.Name)
                and _literal(n.value)
            ):
                out.add((mod, n.target.id))
    return out


def _bindings(mod: str, tree: ast.Module) -> tuple[dict[str, tuple[str, str]], dict[str, str]]:
    """A module's names bound to another module's objects (``from m import f``) or its own
    top-level ones, ``{name: (module, name)}``; and its module aliases, ``{alias: module}``."""
    names: dict[str, tuple[str, str]] = {}
    modules: dict[str, str] = {}
    for n in tree.body:
        if isinstance(n, ast.FunctionDef | ast.Assign | ast.AnnAssign):
            targets = (
                [n.name]
                if isinstance(n, ast.FunctionDef)
                else [t.id for t in (n.targets if isinstance(n, ast.Assign) else [n.target])
                      if isinstance(t, ast.Name)]
            )  # fmt: skip
            names.update({t: (mod, t) for t in targets})
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                names[a.asname or a.name] = (node.module, a.name)
                modules[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                modules[a.asname or a.name] = a.name
    return names, modules


def _names(target: ast.expr) -> Iterator[str]:
    if isinstance(target, ast.Name):
        yield target.id
    elif isinstance(target, ast.Tuple | ast.List):
        for t in target.elts:
            yield from _names(t)


def _assignments(fn: ast.FunctionDef) -> dict[str, list[tuple[int, bool]]]:
    """Each name's assignments in ``fn``: ``(line, whether of a literal)``, in line order;
    ``x += 1`` is none (it carries ``x``'s first type on, into the loop's unification)."""
    out: dict[str, list[tuple[int, bool]]] = {}
    for s in ast.walk(fn):
        if isinstance(s, ast.Assign):
            for t in s.targets:
                for v in _names(t):
                    out.setdefault(v, []).append((s.lineno, _literal(s.value)))
        elif isinstance(s, ast.AnnAssign | ast.For):
            for v in _names(s.target):
                out.setdefault(v, []).append((s.lineno, False))
    return {v: sorted(a) for v, a in out.items()}


def _set_to_a_literal(name: str, line: int, assigned: dict[str, list[tuple[int, bool]]]) -> bool:
    """Whether the last assignment of ``name`` above ``line`` is of a literal (a variable
    first set to a literal, before the loop that counts it on, reaches a call inside it
    as that literal first)."""
    before = [lit for at, lit in assigned.get(name, []) if at < line]
    return bool(before) and before[-1]


def offences(callers: Mapping[str, str], kernel_modules: Mapping[str, str]) -> list[str]:
    """``"module:line: kernel ..."`` for each call in ``callers`` (``{module: source}``) of a
    kernel of ``kernel_modules`` that types an argument as a literal or an omitted default."""
    ktrees = _parse(kernel_modules)
    ks = kernels(ktrees)
    consts = literal_constants(ktrees)
    found = []
    for mod, tree in _parse(callers).items():
        names, modules = _bindings(mod, tree)

        def callee(f: ast.expr, names=names, modules=modules) -> Kernel | None:
            if isinstance(f, ast.Name) and f.id in names:
                return ks.get(names[f.id])
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                m = modules.get(f.value.id)
                return ks.get((m, f.attr)) if m else None
            return None

        for fn in ast.walk(tree):
            if not _is_kernel(fn):
                continue
            assert isinstance(fn, ast.FunctionDef)
            assigned = _assignments(fn)
            for c in ast.walk(fn):
                k = callee(c.func) if isinstance(c, ast.Call) else None
                if k is None or k.inline:
                    continue
                assert isinstance(c, ast.Call)
                for i, a in enumerate(c.args):
                    name = a.id if isinstance(a, ast.Name) else None
                    if _literal(a):
                        why = "a literal"
                    elif name in names and names[name] in consts:
                        why = "a constant set to a literal"
                    elif name is not None and _set_to_a_literal(name, c.lineno, assigned):
                        why = "a variable first set to a literal"
                    else:
                        continue
                    found.append(f"{mod}:{c.lineno}: {k.name}'s argument {i} is {why}")
        for c in ast.walk(tree):
            if not isinstance(c, ast.Call) or any(isinstance(a, ast.Starred) for a in c.args):
                continue
            k = callee(c.func)
            if k is not None and k.defaults and len(c.args) + len(c.keywords) < k.params:
                found.append(f"{mod}:{c.lineno}: {k.name}'s default left out")
    return found
