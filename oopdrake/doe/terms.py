"""Model terms of a regression on coded factors: main effects ``A``, interactions ``A:B``,
squares ``A^2``; named models (linear, 2FI, quadratic), hierarchy, and the parsing of a patsy
right-hand side (with Design-Expert's ``AB`` shorthand and ``A^2``). No Drake here.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Sequence

from patsy import ModelDesc, PatsyError

from oopdrake.errors import UserError

__all__ = [
    "MODEL_ORDERS",
    "SQUARE",
    "full_terms",
    "hierarchical_closure",
    "is_square",
    "missing_parents",
    "model_terms",
    "parse_terms",
    "quadratic_terms",
    "term_factors",
]


#: Suffix of a squared (quadratic) term: ``A^2``.
SQUARE = "^2"
#: Named models (Design-Expert's model orders) accepted as a term list.
MODEL_ORDERS = ("linear", "2fi", "quadratic")


def is_square(term: str) -> bool:
    """True for a squared term such as ``A^2``."""
    return term.endswith(SQUARE)


def term_factors(term: str) -> list[str]:
    """The factor keys a term multiplies, with repeats: ``A:B`` → [A, B], ``A^2`` → [A, A]."""
    if is_square(term):
        return [term[: -len(SQUARE)]] * 2
    return term.split(":")


def _parents(term: str) -> list[str]:
    """The lower-order terms hierarchy asks for: ``A:B:C`` → A, B, C, A:B, ...; ``A^2`` → A."""
    if is_square(term):
        return [term[: -len(SQUARE)]]
    parts = term.split(":")
    return [":".join(c) for order in range(1, len(parts))
            for c in itertools.combinations(parts, order)]


def _term_key(term: str, keys: Sequence[str]) -> tuple[int, tuple[int, ...]]:
    if is_square(term):  # squares after every interaction, as Design-Expert lists them
        return (len(keys) + 1, (keys.index(term[: -len(SQUARE)]),))
    idx = tuple(sorted(keys.index(p) for p in term.split(":")))
    return (len(idx), idx)


def _canonical(parts: Sequence[str], keys: Sequence[str]) -> str:
    return ":".join(sorted(set(parts), key=keys.index))


def full_terms(keys: Sequence[str]) -> list[str]:
    """All main effects and interactions of ``keys`` in standard order (A, B, C, A:B, ...)."""
    keys = list(keys)
    return [
        ":".join(combo) for order in range(1, len(keys) + 1)
        for combo in itertools.combinations(keys, order)
    ]


def quadratic_terms(keys: Sequence[str]) -> list[str]:
    """The full quadratic model: main effects, two-factor interactions and squares."""
    keys = list(keys)
    return ([*keys, *(":".join(c) for c in itertools.combinations(keys, 2))]
            + [f"{k}{SQUARE}" for k in keys])


def model_terms(order: str, keys: Sequence[str]) -> list[str]:
    """The terms of a named model: ``linear``, ``2fi`` or ``quadratic``."""
    keys = list(keys)
    if order == "linear":
        return keys
    if order == "2fi":
        return [*keys, *(":".join(c) for c in itertools.combinations(keys, 2))]
    if order == "quadratic":
        return quadratic_terms(keys)
    raise UserError(f"model {order!r}: allowed {', '.join(MODEL_ORDERS)}")


def _key_set(term: str) -> frozenset[str]:
    return frozenset([term]) if is_square(term) else frozenset(term.split(":"))


def missing_parents(terms: Sequence[str]) -> dict[str, list[str]]:
    """``{term: [missing parent terms]}`` for the terms that break model hierarchy."""
    present = {_key_set(t) for t in terms}
    missing: dict[str, list[str]] = {}
    for term in terms:
        lacking = [p for p in _parents(term) if _key_set(p) not in present]
        if lacking:
            missing[term] = lacking
    return missing


def hierarchical_closure(terms: Sequence[str], keys: Sequence[str]) -> list[str]:
    """``terms`` plus every parent needed for hierarchy, in standard order."""
    keys = list(keys)
    closed: set[str] = set()
    for term in terms:
        closed.add(term if is_square(term) else _canonical(term.split(":"), keys))
        closed.update(p if is_square(p) else _canonical(p.split(":"), keys)
                      for p in _parents(term))
    return sorted(closed, key=lambda t: _term_key(t, keys))


def parse_terms(
    terms: str | Sequence[str] | None,
    keys: Sequence[str],
    add_parents: bool = False,
) -> list[str]:
    """Canonical term list (standard order, ``A:B`` style) from a patsy right-hand side.

    ``None`` or ``""`` -> the full model. Accepts ``"A*B*C"``, ``"A+B+C+A:B"``, ``"A*B + C"``
    and, when every factor key is one character, Design-Expert shorthand such as ``"A+B+AB"``.
    The intercept is always in the model. A non-hierarchical list raises :class:`UserError`
    unless ``add_parents`` is true.
    """
    keys = list(keys)
    if terms is None or (isinstance(terms, str) and not terms.strip()):
        return full_terms(keys)
    if isinstance(terms, str) and terms.strip().lower() in MODEL_ORDERS:
        return model_terms(terms.strip().lower(), keys)
    text = terms if isinstance(terms, str) else " + ".join(terms)
    # A^2 (a square) is not patsy: read it as a placeholder factor, map it back below.
    squares: dict[str, str] = {}

    def square(match: re.Match) -> str:
        key = match.group(1)
        if key not in keys:
            raise UserError(f"terms {text!r}: {key!r} in {key}^2 is not a factor; factors: "
                            f"{', '.join(keys)}")
        squares[f"{key}__sq"] = f"{key}{SQUARE}"
        return f"{key}__sq"

    patsy_text = re.sub(r"(?<![\w)])([A-Za-z][A-Za-z0-9_]*)\s*\^\s*2\b", square, text)
    if "~" in text:
        raise UserError(
            f"terms {text!r}: give only the right-hand side, e.g. 'A+B+C+A:B' (no '~')"
        )
    try:
        desc = ModelDesc.from_formula("~ " + patsy_text)
    except PatsyError as exc:
        raise UserError(f"terms {text!r}: cannot parse ({exc.message})") from None
    if not any(len(t.factors) == 0 for t in desc.rhs_termlist):
        raise UserError(f"terms {text!r}: the intercept cannot be removed ('-1' / '+0')")
    single_chars = all(len(k) == 1 for k in keys)
    result: set[str] = set()
    for term in desc.rhs_termlist:
        if not term.factors:
            continue
        parts: list[str] = []
        if len(term.factors) == 1 and term.factors[0].code.strip() in squares:
            result.add(squares[term.factors[0].code.strip()])
            continue
        for fac in term.factors:
            code = fac.code.strip()
            if code in squares:
                raise UserError(f"terms {text!r}: a square enters only on its own "
                                f"({squares[code]}), not in an interaction")
            if code in keys:
                parts.append(code)
            elif single_chars and code and all(c in keys for c in code) and len(set(code)) == len(
                code
            ):
                parts.extend(code)
            else:
                raise UserError(
                    f"terms {text!r}: {code!r} is not a factor; factors: {', '.join(keys)}"
                )
        result.add(_canonical(parts, keys))
    ordered = sorted(result, key=lambda t: _term_key(t, keys))
    lacking = missing_parents(ordered)
    if lacking:
        if not add_parents:
            detail = "; ".join(f"{t} needs {', '.join(p)}" for t, p in lacking.items())
            raise UserError(
                f"terms {text!r} are not hierarchical ({detail}); add the parent terms "
                "or ask to add them (add_parents / --add-parents)"
            )
        ordered = hierarchical_closure(ordered, keys)
    return ordered
