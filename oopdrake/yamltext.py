"""YAML read and written the one way the project does: safe, unique keys, YAML 1.1 numbers.

PyYAML follows YAML 1.1, which reads ``1e-4`` (no dot in the mantissa) as a *string*; scenario
and design files are written by people who mean the number. :func:`as_number` reads such text
as the number it is, :func:`number_text` writes a float so that YAML 1.1 reads it back as a
float. :func:`load` is ``safe_load`` that also rejects duplicate keys, with one-line messages
that name the file and line; a ``!!python/...`` tag (or any other non-plain tag) is refused as
not allowed rather than reported as a syntax error.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

from oopdrake.errors import UserError

#: A number written in decimal or exponent notation.
FLOAT_TEXT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_TAG = re.compile(r"tag '([^']+)'")


class UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys instead of keeping the last one."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
        except TypeError:  # unhashable key: let the default constructor report it
            break
        if duplicate:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}",
                                                    key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                _construct_unique_mapping)


def error_text(exc: yaml.YAMLError) -> str:
    """One line for a YAML error: where it is and what is wrong."""
    mark = getattr(exc, "problem_mark", None)
    at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    tag = _TAG.search(problem) if isinstance(exc, yaml.constructor.ConstructorError) else None
    if tag is not None:
        name = tag.group(1).replace("tag:yaml.org,2002:", "!!")
        return (f"the YAML tag {name}{at} is not allowed: plain YAML only (numbers, strings, "
                "lists and mappings)")
    return f"YAML syntax error{at}: {problem}"


def load(text: str, where: str) -> Any:
    """Parse YAML text safely; a bad document raises UserError naming ``where``."""
    try:
        return yaml.load(text, Loader=UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise UserError(f"{where}: {error_text(exc)}") from None


def as_number(value: Any) -> Any:
    """``value`` as a float when it is number text (YAML 1.1's ``1e-4``), else unchanged."""
    if isinstance(value, str) and FLOAT_TEXT.match(value.strip()):
        return float(value)
    return value


def finite_number(path: Any, where: str, value: Any) -> float:
    """A finite float from a YAML number or numeric string (``1e-2`` reads as a string in
    YAML 1.1), else a UserError naming the file and the field."""
    if isinstance(value, bool) or value is None:
        raise UserError(f"{path}: {where} = {value!r} is not a number; give a finite number")
    if isinstance(value, int | float):
        number = float(value)
    elif isinstance(value, str):
        number = as_number(value)
        if isinstance(number, str):
            raise UserError(f"{path}: {where} = {value!r} is not a number; give a finite number")
    else:
        raise UserError(f"{path}: {where} is a {type(value).__name__}; give a finite number")
    if not math.isfinite(number):
        raise UserError(f"{path}: {where} = {value!r} must be a finite number")
    return number


def number_text(value: float) -> str:
    """A float as YAML text that YAML 1.1 reads back as the same number (``1.0e-05``)."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    text = repr(value)
    if "e" in text:
        mantissa, exponent = text.split("e")
        if "." not in mantissa:
            mantissa += ".0"
        if exponent[0] not in "+-":
            exponent = "+" + exponent
        text = f"{mantissa}e{exponent}"
    return text
