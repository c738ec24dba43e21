"""Field checks declared once, beside each config field, and one validator that runs them.

A config dataclass declares what each field accepts in its type::

    control_hz: Annotated[float, Number(gt=0)] = 30.0

and calls ``validate(self)`` in ``__post_init__``. A bad value raises
``Exo2DError`` naming the class, the field, what was expected and what was
given: ``EnvConfig.control_hz must be a finite number > 0, got nan``. Rules that
tie two fields together stay in ``__post_init__``, after ``validate``.
"""

from __future__ import annotations

import math
import numbers
import typing
from dataclasses import dataclass, fields
from typing import Annotated, Any, Dict, Optional, Tuple

from .errors import Exo2DError


def _is_number(value: Any) -> bool:
    """A finite real number (numpy's too), not a bool (which Python counts as an int)."""
    return not isinstance(value, bool) and isinstance(value, numbers.Real) and math.isfinite(value)


class Check:
    """One field's rule: ``problem(value, kind)`` is None when the value is fine, else what was expected."""

    def problem(self, value: Any, kind: Any) -> Optional[str]:  # pragma: no cover - an interface
        raise NotImplementedError


@dataclass(frozen=True)
class Number(Check):
    """A finite number within the given bounds; ``whole``: an integer; ``optional``: None is also accepted."""

    gt: Optional[float] = None
    ge: Optional[float] = None
    lt: Optional[float] = None
    le: Optional[float] = None
    whole: bool = False
    optional: bool = False
    unit: str = ""
    """Appended to the bounds in the message ("s", "m", ...)."""

    def expected(self) -> str:
        what = "a whole number" if self.whole else "a finite number"
        unit = f" {self.unit}" if self.unit else ""
        low = (f"> {self.gt:g}" if self.gt is not None else f">= {self.ge:g}" if self.ge is not None else "")
        high = (f"< {self.lt:g}" if self.lt is not None else f"<= {self.le:g}" if self.le is not None else "")
        bounds = " and ".join(b + unit for b in (low, high) if b)
        text = f"{what} {bounds}" if bounds else what
        return f"None or {text}" if self.optional else text

    def accepts(self, value: Any) -> bool:
        if self.whole:
            ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        else:
            ok = _is_number(value)
        return ok and not (
            (self.gt is not None and not value > self.gt) or (self.ge is not None and not value >= self.ge)
            or (self.lt is not None and not value < self.lt) or (self.le is not None and not value <= self.le))

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        if value is None and self.optional:
            return None
        return None if self.accepts(value) else self.expected()


@dataclass(frozen=True)
class Flag(Check):
    """True or False (not 1, 0 or "yes")."""

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        return None if isinstance(value, bool) else "True or False"


@dataclass(frozen=True)
class OneOf(Check):
    """One of the listed values; ``optional``: None is also accepted."""

    values: Tuple[Any, ...]
    optional: bool = False

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        if (value is None and self.optional) or (isinstance(value, str) and value in self.values):
            return None
        listed = ", ".join(repr(v) for v in self.values)
        return f"None or one of {listed}" if self.optional else f"one of {listed}"


@dataclass(frozen=True)
class Instance(Check):
    """An instance of the field's own type (a nested config)."""

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        return None if isinstance(value, kind) else f"a {kind.__name__}"


@dataclass(frozen=True)
class Numbers(Check):
    """A tuple of ``length`` numbers (None: one or more), each one meeting ``each``."""

    length: Optional[int] = None
    each: Number = Number()
    names: str = ""
    """What the numbers are, for the message ("hip, knee, ankle")."""
    empty: bool = False
    """With ``length`` None: whether no numbers at all is fine too."""

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        sequence = isinstance(value, (tuple, list))
        length_ok = sequence and (len(value) >= (0 if self.empty else 1) if self.length is None
                                  else len(value) == self.length)
        if length_ok and all(self.each.accepts(v) for v in value):
            return None
        names = f" ({self.names})" if self.names else ""
        count = self.length or ("any number of" if self.empty else "one or more")
        return f"{count} numbers{names}, each {self.each.expected()}"


@dataclass(frozen=True)
class Interval(Check):
    """A pair (low, high) of finite numbers with low < high (``closed``: low <= high), inside ``within``."""

    closed: bool = False
    within: Optional[Tuple[float, float]] = None
    contains: Optional[float] = None
    """A value the interval must contain (e.g. 0, the standing pose)."""
    optional: bool = False

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        if value is None and self.optional:
            return None
        ok = isinstance(value, (tuple, list)) and len(value) == 2 and all(_is_number(v) for v in value)
        ok = ok and (value[0] <= value[1] if self.closed else value[0] < value[1])
        ok = ok and (self.within is None or self.within[0] <= value[0] and value[1] <= self.within[1])
        ok = ok and (self.contains is None or value[0] <= self.contains <= value[1])
        if ok:
            return None
        text = "(low, high) with low " + ("<=" if self.closed else "<") + " high"
        if self.within is not None:
            text += f", both in [{self.within[0]:g}, {self.within[1]:g}]"
        if self.contains is not None:
            text += f", containing {self.contains:g}"
        return f"None or {text}" if self.optional else text


@dataclass(frozen=True)
class Names(Check):
    """A tuple of names, each among ``among`` (``nonempty``: at least one)."""

    among: Tuple[str, ...]
    nonempty: bool = False

    def problem(self, value: Any, kind: Any) -> Optional[str]:
        ok = isinstance(value, (tuple, list)) and all(isinstance(v, str) and v in self.among for v in value)
        if ok and (value or not self.nonempty):
            return None
        return ("one or more" if self.nonempty else "names") + f" among {', '.join(self.among)}"


_TABLES: Dict[type, Tuple[Tuple[str, Check, Any], ...]] = {}


def checks_of(cls: type) -> Tuple[Tuple[str, Check, Any], ...]:
    """(field name, its check, its declared type) for each checked field of a dataclass, read once per class."""
    table = _TABLES.get(cls)
    if table is None:
        hints = typing.get_type_hints(cls, include_extras=True)
        rows = []
        for f in fields(cls):
            hint = hints.get(f.name)
            found = [m for m in getattr(hint, "__metadata__", ()) if isinstance(m, Check)]
            if found:
                rows.append((f.name, found[0], typing.get_args(hint)[0]))
        table = _TABLES[cls] = tuple(rows)
    return table


def validate(config: Any, says: Optional[Dict[str, str]] = None) -> None:
    """Raise ``Exo2DError`` for the first field of ``config`` its declared check refuses.

    ``says`` names fields in the message in the user's words instead of
    ``Class.field`` (settings typed at the command line: ``{"window": "the window"}``).
    """
    for name, check, kind in checks_of(type(config)):
        value = getattr(config, name)
        expected = check.problem(value, kind)
        if expected is not None:
            where = (says or {}).get(name, f"{type(config).__name__}.{name}")
            raise Exo2DError(f"{where} must be {expected}, got {value!r}")


# The common kinds, to write in a field's type: ``thigh_length: Positive = 0.4``.
Positive = Annotated[float, Number(gt=0)]
"""A finite number > 0."""
NonNegative = Annotated[float, Number(ge=0)]
"""A finite number >= 0."""
Finite = Annotated[float, Number()]
"""Any finite number."""
Switch = Annotated[bool, Flag()]
"""True or False."""
Count = Annotated[int, Number(whole=True, ge=1)]
"""A whole number >= 1."""
Nested = Instance()
"""An instance of the field's own type: ``body: Annotated[BodyConfig, Nested]``."""
