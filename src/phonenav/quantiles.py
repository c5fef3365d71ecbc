"""Chi-square, normal and Student's t quantiles from :mod:`scipy.special` (scipy.stats takes most of a second to import).

The same functions scipy.stats evaluates for these distributions, so the values are identical:
``chi2.isf(p, k) = chdtri(k, p)``, ``chi2.ppf(q, k) = 2 gammaincinv(k/2, q)``,
``norm.isf(p) = -ndtri(p)``, ``norm.ppf(q) = ndtri(q)``, ``t.ppf(q, k) = stdtrit(k, q)``.
"""

from __future__ import annotations

import numpy as np
from scipy import special


def chi2_isf(p, k):
    """``x`` with ``P(X > x) = p`` for ``X ~ chi2(k)``.

    Args:
        p: upper-tail probability (scalar or array), in (0, 1).
        k: degrees of freedom (scalar or array), > 0.
    """
    return special.chdtri(k, p)


def chi2_ppf(q, k):
    """``x`` with ``P(X <= x) = q`` for ``X ~ chi2(k)``.

    Args:
        q: lower-tail probability (scalar or array), in (0, 1).
        k: degrees of freedom (scalar or array), > 0.
    """
    return 2.0 * special.gammaincinv(np.asarray(k) / 2.0, q)


def norm_isf(p):
    """``x`` with ``P(Z > x) = p`` for a standard normal ``Z``.

    Args:
        p: upper-tail probability (scalar or array), in (0, 1).
    """
    return -special.ndtri(p)


def norm_ppf(q):
    """``x`` with ``P(Z <= x) = q`` for a standard normal ``Z``.

    Args:
        q: lower-tail probability (scalar or array), in (0, 1).
    """
    return special.ndtri(q)


def t_ppf(q, k):
    """``x`` with ``P(T <= x) = q`` for Student's ``T`` with ``k`` degrees of freedom.

    Args:
        q: lower-tail probability (scalar or array), in (0, 1).
        k: degrees of freedom (scalar or array), > 0.
    """
    return special.stdtrit(k, q)
