"""The shapes ``measure`` knows: how many rests each needs, what the rests are called, the model
the geometry fits and the quantities it reports.

One registry, :data:`SHAPES`, used by the geometry (templates, rest counts), the simulator
(waypoints), the plots and reports (corner labels), the CLI (choices) and the accuracy studies
(quantities). Adding a shape is adding one :class:`Shape` here plus its fit in
:mod:`phonenav.geometry` (see ARCHITECTURE.md).

Templates: a cuboid shape's rest ``i`` is modelled as ``P_i = O + R [L T_i0, W T_i1, H T_i2]``
(origin O at corner A, orientation R in SO(3); see :func:`phonenav.geometry.fit_cuboid`), with
``T`` the (K, 3) template. ``H`` is signed along the face normal ``R e3``; the simulator puts the
floor corner below the table top (:meth:`Shape.waypoints`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class ShapeError(ValueError):
    """The rests found do not fit the requested shape (too few, too many, degenerate)."""


@dataclass(frozen=True)
class Shape:
    """One measurable shape and the protocol that goes with it.

    Args:
        name: the CLI/API name (``"box"``).
        n_rests: rests the protocol has; exactly this many when ``exact``, else at least this many.
        exact: whether the count is exact (rectangle, box) or a minimum (polygon, path).
        closed: the last rest is back on the first corner.
        labels: corner labels of the protocol's rests in order (exact shapes); open shapes label
            rests A, B, C, ... (see :meth:`corner_labels`).
        template: (K, 3) coefficients of (L, W, H) per rest for a cuboid fit, or None.
        size_names: the sizes a simulation of the shape takes (``("L", "W", "H")``), empty when it
            takes points instead.
        quantities: what the measurement reports, attributes of the result (m, m^2, m^3).
        order: the visiting order in words, for messages.
    """

    name: str
    n_rests: int
    exact: bool
    closed: bool
    labels: tuple[str, ...] = ()
    template: np.ndarray | None = field(default=None, compare=False, repr=False)
    size_names: tuple[str, ...] = ()
    quantities: tuple[str, ...] = ()
    order: str = ""

    @property
    def is_cuboid(self) -> bool:
        """Fitted as a rectangle/box (a template) rather than free vertices or a path."""
        return self.template is not None

    def corner_labels(self, n: int | None = None) -> list[str]:
        """Labels of ``n`` rests (default: the protocol's count): A, B, C, D, A (rectangle), ..., A' (box).

        Args:
            n: number of rests to label; open shapes wrap after Z.
        """
        n = self.n_rests if n is None else int(n)
        if self.exact and n == len(self.labels):
            return list(self.labels)
        names = [chr(ord("A") + k % 26) for k in range(n)]
        if self.closed and n > 1:
            names[-1] = "A"
        return names

    def waypoints(self, size) -> np.ndarray:
        """(K, 3) corner positions in the table's frame (m) for a simulated run of a cuboid shape.

        ``template * [L, W, -H]``: the top face in the x-y plane starting at A = 0, the floor
        corner ``H`` below A.

        Args:
            size: (L, W) or (L, W, H), m.
        """
        if self.template is None:
            raise ShapeError(f"the {self.name} is given by points, not sizes")
        need = len(self.size_names)
        s = np.asarray(size, float).reshape(-1)
        if s.size < need:
            raise ShapeError(f"the {self.name} needs {need} sizes ({', '.join(self.size_names)}), got {s.size}")
        scale = np.zeros(3)
        scale[:need] = s[:need]
        scale[2] = -scale[2]
        return self.template * scale

    def check_count(self, n_rests: int) -> None:
        """Raise :class:`ShapeError` when ``n_rests`` does not suit this shape, saying found vs needed.

        Args:
            n_rests: number of corners (rests, jolts merged) found.
        """
        need = self.n_rests
        if n_rests == 0:
            raise ShapeError(f"the phone never rests: no rests found, the {self.name} needs {need}"
                             + ("" if self.exact else " or more") + " (hold it still ~2 s on each corner)")
        if self.exact:
            if n_rests < need:
                raise ShapeError(f"found {n_rests} rest(s), the {self.name} needs {need} ({self.order}); "
                                 "hold the phone still ~2 s on each corner")
            if n_rests > need:
                raise ShapeError(f"found {n_rests} rests, the {self.name} needs exactly {need} ({self.order}); "
                                 "was the phone put down between corners? (--shape path measures all rests)")
        elif n_rests < need:
            raise ShapeError(f"found {n_rests} rest(s), {self.order} needs at least {need}")


def _cuboid_template(box: bool) -> np.ndarray:
    T = np.zeros((6 if box else 5, 3))
    T[:5, :2] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]
    if box:
        T[5, 2] = 1.0
    return T


#: Every shape ``measure`` knows, by name, in the order the CLI lists them.
SHAPES: dict[str, Shape] = {s.name: s for s in (
    Shape("rectangle", 5, True, True, ("A", "B", "C", "D", "A"), _cuboid_template(False), ("L", "W"),
          ("length", "width", "area"), "A, B, C, D, A"),
    Shape("box", 6, True, True, ("A", "B", "C", "D", "A", "A'"), _cuboid_template(True), ("L", "W", "H"),
          ("length", "width", "height", "area", "volume"), "A, B, C, D, A, and the floor corner below A"),
    Shape("polygon", 4, False, True, quantities=("area",),
          order="a closed polygon (3 corners and back to the first)"),
    Shape("path", 2, False, False, quantities=("length",), order="a path"),
)}

#: The names, for argparse ``choices``.
NAMES: tuple[str, ...] = tuple(SHAPES)


def get_shape(shape: str | Shape) -> Shape:
    """The registered :class:`Shape` called ``shape`` (a Shape is returned as it is).

    Args:
        shape: a name from :data:`NAMES` or a Shape.
    """
    if isinstance(shape, Shape):
        return shape
    try:
        return SHAPES[shape]
    except (KeyError, TypeError):
        raise ShapeError(f"unknown shape {shape!r} (choose from {', '.join(NAMES)})") from None


def check_rest_count(n_rests: int, shape: str | Shape) -> None:
    """Raise :class:`ShapeError` when ``n_rests`` does not suit ``shape`` (see :meth:`Shape.check_count`).

    Args:
        n_rests: number of corners found.
        shape: shape name or Shape.
    """
    get_shape(shape).check_count(n_rests)
