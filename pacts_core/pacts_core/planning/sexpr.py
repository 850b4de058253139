"""A small reader for PDDL s-expressions (goal formulas, ground atoms and actions, file headers).

Whole domain and problem files go through unified-planning's reader; this one parses the short
strings that arrive at run time (goals from a service call, skill actions from YAML) so that
errors can name the exact predicate or object that is wrong.
"""

import re

from pacts_core.planning.errors import PddlError

# Parentheses, or a run of characters that are neither space, parenthesis nor comment start.
_TOKEN = re.compile(r"\(|\)|[^\s();]+")
_COMMENT = re.compile(r";[^\n]*")
_QUOTE_LIMIT = 120  # quote short inputs whole in errors; name long ones (files) by label only

SExpr = str | list["SExpr"]


def parse_sexpr(text: str, *, what: str = "PDDL expression") -> SExpr:
    """Parse exactly one s-expression; PDDL is case-insensitive, so names come back lower case.
    Errors in a text of several lines name the line."""
    where = f"{what} {text!r}" if len(text) <= _QUOTE_LIMIT else what
    blanked = _COMMENT.sub(lambda m: " " * len(m.group()), text.lower())  # offsets kept

    def line(offset: int) -> str:
        return f" at line {text.count(chr(10), 0, offset) + 1}" if "\n" in text else ""

    tokens = list(_TOKEN.finditer(blanked))
    if not tokens:
        raise PddlError(f"{where} is empty")
    stack: list[list[SExpr]] = [[]]
    opened: list[int] = []  # offsets of the '(' still open
    for match in tokens:
        token = match.group()
        if token == "(":
            stack.append([])
            opened.append(match.start())
        elif token == ")":
            if len(stack) == 1:
                raise PddlError(f"{where} has an unbalanced ')'{line(match.start())}")
            closed = stack.pop()
            opened.pop()
            stack[-1].append(closed)
        else:
            stack[-1].append(token)
    if len(stack) > 1:
        raise PddlError(f"{where} is missing {len(stack) - 1} closing ')' (the '('"
                        f"{line(opened[-1])} is never closed)")
    top = stack[0]
    if len(top) != 1:
        raise PddlError(f"{where} holds {len(top)} expressions where one was expected")
    return top[0]


def to_text(expr: SExpr) -> str:
    """Write an s-expression back in canonical PDDL spacing: `(packed red)`."""
    if isinstance(expr, str):
        return expr
    return "(" + " ".join(to_text(e) for e in expr) + ")"
