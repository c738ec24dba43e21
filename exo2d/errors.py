"""The one exception type the CLI turns into a one-line message."""


class Exo2DError(ValueError):
    """A problem with the user's input (a file, a value, a model) described in one sentence."""


def check_numbers(config: object, names: tuple, minimum: float = 0.0, strict: bool = False) -> None:
    """Raise ``ValueError`` naming ``Class.field`` unless each named field is a finite number >= ``minimum`` (> if ``strict``)."""
    import math

    for name in names:
        value = getattr(config, name)
        ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
        ok = ok and (value > minimum if strict else value >= minimum)
        if not ok:
            bound = f"> {minimum:g}" if strict else f">= {minimum:g}"
            raise Exo2DError(f"{type(config).__name__}.{name} must be a finite number {bound}, got {value!r}")
