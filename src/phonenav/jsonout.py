"""``to_dict()`` / ``to_json()`` for result objects, one rule for all (as pandas has it).

``to_dict()`` returns the JSON output as a dict (SI units in the keys: ``length_m``), ``to_json()``
the same as a string; ``to_json_dict()`` is the old name of ``to_dict()``, kept for one release.
A class defines either ``to_dict`` or ``to_json_dict``; the mixin supplies the others.
"""

from __future__ import annotations

import json


#: Most numbers :meth:`JsonOutput.__repr__` shows.
REPR_MAX_ITEMS = 10


class JsonOutput:
    """Mixin: ``to_dict``, ``to_json`` and the old ``to_json_dict`` from whichever of the dict methods a class defines."""

    def to_dict(self) -> dict:
        """The JSON output as a dict (keys carry their units)."""
        own = type(self).to_json_dict
        if own is JsonOutput.to_json_dict:
            raise NotImplementedError(f"{type(self).__name__} defines neither to_dict nor to_json_dict")
        return own(self)

    def to_json_dict(self) -> dict:
        """Old name of :meth:`to_dict` (kept for one release)."""
        own = type(self).to_dict
        if own is JsonOutput.to_dict:
            raise NotImplementedError(f"{type(self).__name__} defines neither to_dict nor to_json_dict")
        return own(self)

    def __repr__(self) -> str:
        """The class and the output's top-level numbers (4 significant digits, keys with units)."""
        d = self.to_dict()
        parts = [f"{k}={v}" for k, v in d.items() if k in ("shape", "mount", "model") and isinstance(v, str)]
        for k, v in d.items():
            if isinstance(v, bool) or v is None:
                continue
            if isinstance(v, (int, float)):
                parts.append(f"{k}={v:.4g}")
            elif isinstance(v, list) and 0 < len(v) <= 3 and all(isinstance(x, (int, float)) for x in v):
                parts.append(f"{k}=[{', '.join(f'{x:.4g}' for x in v)}]")
            if len(parts) >= REPR_MAX_ITEMS:
                parts.append("...")
                break
        if d.get("reliable") is False:
            parts.append("NOT RELIABLE")
        return f"<{type(self).__name__} {', '.join(parts)}>"

    def to_json(self, indent: int | None = 2) -> str:
        """The JSON output as a string (NaN and infinities as ``null``).

        Args:
            indent: spaces per level (None: one line).
        """
        from .provenance import json_safe

        return json.dumps(json_safe(self.to_dict()), indent=indent)


__all__ = ["JsonOutput"]
