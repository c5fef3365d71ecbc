"""Where a rest ends and a move begins: the change point of a move's onset.

Around a boundary the normalised residuals ``e_j = [(F_j - F_ref)/s_a, (w_j - w_ref)/s_w]`` (6
channels: gyro-compensated specific force and gyro, dimensionless; ``F_ref``, ``w_ref`` their
means over the rest's samples next to the window, its *core*) are explained by

    H0 (rest):           e_j = n_j
    H1 (onset at t_c):   e_j = sum_{m=1..M} r_m x_j^m + n_j,   x_j = (t_j - t_c)_+

(time reversed for a rest's start: the move ends at ``t_c``). A move from rest starts with zero
acceleration and rate and rises smoothly: a minimum-jerk translation's acceleration rises
linearly, a hand's wobble or a turn about the vertical rate quadratically; ``M = 2`` fits both
over the first ~0.1-0.2 s. ``r_m`` (per channel) are fitted by least squares, and the onset
maximises the generalised likelihood ratio

    Lambda(c) = sum_channels e' X_c (X_c' X_c)^-1 X_c' e        (chi2(6 M) under H0 at a fixed c)

over the candidates ``c`` of one fixed window (the same samples for every ``c``, so the values
compare). The rest's last sample is ``t_c``: the model is zero there and rises after it.

The noise ``n`` is white unless the hand trembles: then it is white noise plus a band-limited
tremor (5-10 Hz, up to hundreds of times the sensor noise), and both ``e`` and every regressor
column are passed through the prediction-error filter of an AR(``p``) model fitted per channel
on the core (the tremor is predictable from its past, a move's onset is not): after it, the
null is white again. The whitened GLR is the same statistic in the whitened domain.

A boundary known only to a few tenths of a second (a rest found on the low-passed data, whose
Gaussian smears each move ~0.3 s into the rest) is walked: the window steps outward from inside
the rest until ``Lambda`` is significant, then re-centres on the onset it found until it stays.
"""

from __future__ import annotations

import numpy as np

from ..quantiles import chi2_isf

#: The whitening's AR order is at most the core's samples over this (an over-fitted predictor
#: whitens its own core and little else).
AR_SAMPLES = 10

#: The channels of ``E`` (accelerometer x, y, z, gyro x, y, z) whose onset may not change sign.
NO_SWING = np.array([True, True, True, False, False, False])


def ar_fit(x: np.ndarray, order: int) -> np.ndarray:
    """Least-squares AR(``order``) coefficients per channel: ``x_j = sum_i a_i x_{j-i} + u_j``.

    Args:
        x: (n, k) samples (mean removed), n > 2 order.
        order: ``p``.

    Returns:
        (p, k) coefficients ``a``.
    """
    n, k = x.shape
    a = np.zeros((order, k))
    if order <= 0 or n <= 2 * order:
        return a[:0] if order <= 0 else a
    for j in range(k):
        X = np.column_stack([x[order - i:n - i, j] for i in range(1, order + 1)])
        a[:, j] = np.linalg.lstsq(X, x[order:, j], rcond=None)[0]
    return a


def prediction_error(x: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``u_j = x_j - sum_i a_i x_{j-i}`` along the second-to-last axis (``x`` (..., n, k), ``a``
    (p, k)); the first rows use the samples there are.

    Args:
        x: (..., n, k) samples.
        a: (p, k) AR coefficients (:func:`ar_fit`).
    """
    out = x.copy()
    for i in range(1, a.shape[0] + 1):
        out[..., i:, :] -= a[i - 1] * x[..., :-i, :]
    return out


def onset_statistic(e: np.ndarray, t: np.ndarray, cand: np.ndarray, degree: int = 2,
                    a: np.ndarray | None = None, skip: int = 0, no_swing=None) -> np.ndarray:
    """``Lambda(c)`` (module docstring) for each candidate index ``c`` of one window.

    Args:
        e: (n, k) residuals, oriented so that the move follows the rest (dimensionless).
        t: (n,) their times, increasing, s.
        cand: (C,) candidate indices into ``e``: the model rises after ``t[c]``.
        degree: ``M``.
        a: (p, k) AR coefficients to whiten with, or None (white noise).
        skip: leading rows that only start the whitening filter (not fitted).
        no_swing: (k,) bool, channels whose onset may not change sign (:func:`_gain`); None: all.

    Returns:
        (C,) ``Lambda``.
    """
    span = max(float(t[-1] - t[0]), 1e-9)
    x = np.clip(t[None, :] - t[cand][:, None], 0.0, None) / span  # (C, n)
    X = np.stack([x**m for m in range(1, degree + 1)], axis=-1)  # (C, n, M)
    xmax = x[:, -1]
    k = e.shape[1]
    ns = np.ones(k, bool) if no_swing is None else np.asarray(no_swing, bool)
    if a is None or len(a) == 0:
        G = np.einsum("cnd,cne->cde", X[:, skip:], X[:, skip:])
        b = np.einsum("cnd,nk->cdk", X[:, skip:], e[skip:])
        return _gain(G[:, None], np.swapaxes(b, 1, 2), xmax, ns).sum(axis=1)
    ew = prediction_error(e, a)[skip:]
    lam = np.zeros(len(cand))
    for j in range(e.shape[1]):
        Xw = prediction_error(X, np.repeat(a[:, j:j + 1], degree, axis=1))[:, skip:]
        G = np.einsum("cnd,cne->cde", Xw, Xw)
        b = np.einsum("cnd,n->cd", Xw, ew[:, j])
        lam += _gain(G[:, None], b[:, None], xmax, ns[j:j + 1])[:, 0]
    return lam


def _gain(G, b, xmax, no_swing):
    """Least-squares gain ``b' G^-1 b`` per candidate and channel (``G`` (C, 1|k, M, M), ``b``
    (C, k, M)). For ``M = 2``, on the ``no_swing`` channels (the translation), the onset
    ``r_1 x + r_2 x^2`` must rise linearly: a hand reaching for the next corner starts with a
    finite jerk towards it (a reaching movement's speed is bell-shaped), the curvature only bends
    that ramp (``|r_2| xmax <= |r_1|``) and it does not first swing the other way; its wobble may
    turn the phone any way (the rate's onset may be quadratic). Where the fit breaks that, the
    ramp alone is fitted (without this a parabola starting early mimics a late, weak ramp)."""
    M = b.shape[-1]
    ridge = 1e-12 * np.eye(M)
    r = np.linalg.solve(G + ridge, b[..., None])[..., 0]
    full = (b * r).sum(axis=-1)
    if M != 2:
        return full
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -r[..., 0] / r[..., 1]
        ramp = np.nan_to_num(b[..., 0] ** 2 / G[..., 0, 0])
    x1 = xmax[:, None]
    bad = ((root > 0) & (root < x1)) | (np.abs(r[..., 1]) * x1 > np.abs(r[..., 0]))
    return np.where(bad & no_swing[None, :], ramp, full)


def fit_onset(E: np.ndarray, t: np.ndarray, b: int, end: bool, rest: tuple, reach: int, tail: int,
              core: int, degree: int = 2, order: int = 0, no_swing=None):
    """The onset nearest boundary ``b`` of one rest: ``(b_new, Lambda_max)``.

    The window holds ``reach`` candidates on each side of ``b`` plus ``tail`` samples of the move
    beyond the last; the core is up to ``core`` rest samples next to the window on the rest's
    side (inside ``rest``).

    Args:
        E: (N, k) normalised signals (module docstring, before subtracting the reference).
        t: (N,) times, s.
        b: the boundary: ``i_end`` of a rest end (``end``), ``i_start`` of a rest start.
        end: True for the end of a rest (the move after it), False for its start.
        rest: ``(i_start, i_end)`` of the rest (the core stays inside).
        reach: candidates on each side of ``b``, samples.
        tail: move samples after the last candidate, samples.
        core: reference samples, at most.
        degree: ``M``.
        order: AR order of the whitening (0: white).
        no_swing: (k,) channels whose onset may not change sign (None: all).

    Returns:
        ``(b_new, Lambda, Lambda_b)``: the refined boundary (same convention as ``b``), its
        statistic and the statistic of ``b`` itself; ``(b, 0.0, 0.0)`` when there is no room for a
        window or a core.
    """
    n = len(t)
    lo, hi = rest
    if end:
        w0, w1 = b - reach, min(b + reach + tail, n)
        r0, r1 = max(lo, w0 - core), w0
    else:
        w0, w1 = max(b - reach - tail, 0), b + reach
        r0, r1 = w1, min(hi, w1 + core)
    order = min(order, (r1 - r0) // AR_SAMPLES)  # an AR fit needs ~AR_SAMPLES samples per coefficient
    if w0 < 0 or w1 > n or r1 - r0 < 8 or w1 - w0 < 2 * degree + 4:
        return b, 0.0, 0.0
    ref = E[r0:r1].mean(axis=0)
    if end:
        e, tt, ctx = E[w0:w1] - ref, t[w0:w1], E[max(r0, w0 - order):w0] - ref
        core_e = E[r0:r1] - ref
    else:
        e, tt, ctx = (E[w0:w1] - ref)[::-1], -t[w0:w1][::-1], (E[w1:min(r1, w1 + order)] - ref)[::-1]
        core_e = (E[r0:r1] - ref)[::-1]
    ncand = min(2 * reach, len(tt) - degree - 2)
    if ncand < 1:
        return b, 0.0, 0.0
    cand = np.arange(ncand)
    a = None
    skip = 0
    if order > 0:
        a = ar_fit(core_e, order)
        skip = len(ctx)
        tc = (t[w0 - skip:w0] if end else -t[w1:w1 + skip][::-1])
        e, tt, cand = np.vstack([ctx, e]), np.concatenate([tc, tt]), cand + skip
    lam = onset_statistic(e, tt, cand, degree, a, skip, no_swing)
    c = int(np.argmax(lam))
    j = int(cand[c]) - skip  # index into the window (oriented)
    jb = (b - 1 - w0) if end else (w1 - 1 - b)  # the candidate of ``b`` itself
    at_b = float(lam[jb]) if 0 <= jb < len(lam) else -np.inf
    return (w0 + j + 1 if end else w1 - 1 - j), float(lam[c]), at_b


def refine_onset(E, t, b, end, rest, fs, cfg, order=0, walk=False, limit=None):
    """``(b_new, found)``: boundary ``b`` moved to the onset (module docstring).

    Without ``walk`` one fit around ``b`` and re-centring while it moves; with ``walk`` the window
    first steps outward from ``b`` (inside the rest) by ``onset_reach_s`` until the onset is
    significant at ``onset_walk_p`` (stricter: a trembling rest's whitened null is only close to
    chi2, and a move's onset, once in the window, is far above it). A boundary moves only where
    the onset found beats the boundary it started from by ``chi2.isf(onset_move_p, 1)`` (a weak,
    slow onset fits many places about equally). The boundary never passes ``limit`` (the neighbouring rest's far edge) and moves
    at most ``onset_walk_s`` (walk) or ``onset_max_shift_s``.

    Args:
        E: (N, k) normalised signals.
        t: (N,) times, s.
        b: boundary sample (``i_end`` for an end, ``i_start`` for a start).
        end: True for a rest's end.
        rest: ``(i_start, i_end)`` of the rest.
        fs: sample rate, Hz.
        cfg: :class:`~phonenav.rests.RestConfig` (the ``onset_*`` fields).
        order: AR order of the whitening (0: white noise).
        walk: step outward first (a boundary known to a few tenths of a second).
        limit: sample the boundary may not pass (None: the recording's end).
    """
    n = len(t)
    reach = max(2, int(round(cfg.onset_reach_s * fs)))
    tail = max(1, int(round(cfg.onset_tail_s * fs)))
    core = max(8, int(round(cfg.onset_core_s * fs)))
    dof = E.shape[1] * cfg.onset_degree
    thr = float(chi2_isf(cfg.onset_walk_p if walk else cfg.onset_p, dof))
    sgn = 1 if end else -1
    lim = (n if end else 0) if limit is None else int(limit)
    most = int(round((cfg.onset_walk_s if walk else cfg.onset_max_shift_s) * fs))

    def clip(x):
        x = min(max(x, b - most), b + most)
        return int(min(x, lim) if end else max(x, lim))

    def fit(x, r, tl=tail):
        return fit_onset(E, t, x, end, r, reach, tl, core, cfg.onset_degree, order, NO_SWING)

    # a walk looks with a long tail of the move: once the onset is in the window, the evidence is
    # far above anything a trembling rest makes; the re-centring then uses the short one
    wtail = max(tail, int(round(cfg.onset_walk_tail_s * fs))) if walk else tail
    thr_fine = float(chi2_isf(cfg.onset_p, dof))
    move = float(chi2_isf(cfg.onset_move_p, 1))
    bb = b
    if walk:
        # a coarse boundary may lie past the onset too: start the walk further inside
        back = int(round(cfg.onset_walk_back_s * fs))
        bb = min(b, max(rest[0] + reach + 8, b - back)) if end else max(b, min(rest[1] - reach - 8, b + back))
        # the null as this rest shows it: windows further inside (a hand's tremor, whitened, is
        # only close to white; its drift and fade leave more than chi2 allows)
        inner = [bb - sgn * (reach + wtail + j * reach) for j in range(3)]  # windows short of bb
        null = [fit(x, rest, wtail)[1] for x in inner if rest[0] + reach + 8 <= x <= rest[1] - reach - 8]
        if null:
            thr = max(thr, cfg.onset_null_factor * max(null))
    while True:
        nb, lam, at_b = fit(bb, rest, wtail)
        if lam > thr:
            break
        if walk and (lim == n if end else lim == 0) and abs(lim - b) <= most and (
                abs(bb - lim) <= reach + wtail or not (0 < bb + sgn * reach < n)):
            return lim, True  # no move before the recording's edge: the rest reaches it
        if not walk or sgn * (bb - b) + reach > most or not (0 < bb + sgn * reach < n):
            return b, False
        bb = bb + sgn * reach
    if not walk and lam - at_b < move:  # the detector's boundary fits as well: keep it
        return b, True
    nb = clip(nb)
    for _ in range(4):  # re-centre while the onset found lies in the outer half of the search
        if abs(nb - bb) <= reach // 2:
            break
        bb = nb
        r = (rest[0], max(rest[1], bb)) if end else (min(rest[0], bb), rest[1])
        nb2, lam2, at2 = fit(bb, r)
        if lam2 <= (thr_fine if walk else thr) or lam2 - at2 < move:
            break
        nb = clip(nb2)
    if walk:  # once more with the short tail, centred on what the walk found
        r = (rest[0], max(rest[1], nb)) if end else (min(rest[0], nb), rest[1])
        nb2, lam2, _ = fit(nb, r)
        if lam2 > thr_fine:
            nb = clip(nb2)
    return nb, True


def refine_segments(E: np.ndarray, t: np.ndarray, seg: np.ndarray, fs: float, cfg, orders=None,
                    walks=None) -> np.ndarray:
    """Rest segments ``(K, 2)`` (``[i_start, i_end)``) with each inner boundary moved to its onset
    (:func:`refine_onset`); the recording's ends stay. Neighbours never overlap.

    Args:
        E: (N, k) normalised signals.
        t: (N,) times, s.
        seg: (K, 2) rest samples, in time order.
        fs: sample rate, Hz.
        cfg: :class:`~phonenav.rests.RestConfig`.
        orders: per rest, the AR order of its whitening (None: white everywhere).
        walks: per rest, whether its boundaries are walked (None: none).
    """
    out = np.array(seg, dtype=np.int64).reshape(-1, 2).copy()
    n = len(t)
    K = len(out)
    for k in range(K):
        a, b = int(seg[k, 0]), int(seg[k, 1])
        order = 0 if orders is None else int(orders[k])
        walk = False if walks is None else bool(walks[k])
        if b < n:
            lim = int(seg[k + 1, 0]) if k + 1 < K else n
            out[k, 1] = refine_onset(E, t, b, True, (a, b), fs, cfg, order, walk, lim)[0]
        if a > 0:
            lim = int(seg[k - 1, 1]) if k > 0 else 0
            out[k, 0] = refine_onset(E, t, a, False, (a, b), fs, cfg, order, walk, lim)[0]
    for k in range(1, K):
        if out[k, 0] < out[k - 1, 1]:
            mid = (out[k, 0] + out[k - 1, 1]) // 2
            out[k - 1, 1], out[k, 0] = mid, mid
    return out
