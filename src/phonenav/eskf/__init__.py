"""Error-state Kalman filter with ZUPT/ZARU and an RTS smoother (seed ch. 6, appendix A).

The package: :mod:`~phonenav.eskf.state` (names of the state, flags, modes),
:mod:`~phonenav.eskf.noise` (noise from the profile), :mod:`~phonenav.eskf.model` (the numpy
reference error model and Van Loan discretisation), :mod:`~phonenav.eskf.initial`,
:mod:`~phonenav.eskf.schedule` (the epochs), the numba kernels (:mod:`~phonenav.eskf.discrete`,
:mod:`~phonenav.eskf.linalg`, :mod:`~phonenav.eskf.forward`, :mod:`~phonenav.eskf.smoother`,
their arguments in :mod:`~phonenav.eskf.bundles`), :mod:`~phonenav.eskf.config` and
:func:`~phonenav.eskf.filter.run_filter`.

Nominal state: ``R_nb`` (quaternion ``[x,y,z,w]``), ``v``, ``p`` in the level frame n (:mod:`phonenav.frames`), accelerometer bias
``b_a`` and gyro bias ``b_g`` (body, SI). Sensor model: ``f~ = f + b_a + n_a``,
``w~ = w + b_g + n_g``; the mechanisation (:func:`phonenav.strapdown.nav_step`) integrates
``f^ = f~ - b_a^``, ``w^ = w~ - b_g^``. Errors are *true minus estimate* (Hallingstad):
``dp = p - p~``, ``dv = v - v~``, ``db = b - b^``, so ``df = f - f^ = -db_a - n_a``,
``dw = -db_g - n_g``. Error state ``dx = [dp, dv, eps, db_a, db_g]`` (15).

Attitude error referred to n (``attitude="n"``, ``R = (I + S(eps)) R~``)::

    d dp/dt = dv
    d dv/dt = -S(R~ f^) eps + R~ df   = -S(R~ f^) eps - R~ db_a - R~ n_a
    d eps/dt = R~ dw                  = -R~ db_g - R~ n_g

referred to the body (``attitude="b"``, ``R = R~ (I + S(eps))``)::

    d dv/dt = -R~ S(f^) eps - R~ db_a - R~ n_a
    d eps/dt = -S(w^) eps - db_g - n_g

Bias errors: ``d db/dt = -db/tau + w_b`` (``bias_model="gauss_markov"``) or ``d db/dt = w_b``
(``"random_walk"``, default: it bounds the GM wander from above over any interval and does not
let the turn-on bias decay). Driving density ``q_b^2 = 2 sigma_inst^2 / tau + RRW^2``; initial
variance ``sigma_turnon^2 + sigma_inst^2 + fixed^2``.

White-noise densities include the quantisation (``LSB^2/12`` per sample = density
``LSB^2/(12 fs)``). Scale-factor and misalignment errors are *not* observable by ZUPTs on level
moves (velocity is pinned at both ends of a move, which a constant scale error does not
disturb): they are not states here; their corner covariance is added exactly, as a common
error of all sides, by :func:`phonenav.geometry.sensor_error_covariance` (``B Sigma_E B'``).
``FilterConfig.unmodelled`` optionally covers them in the filter instead, as
acceleration-proportional white noise (:func:`~phonenav.eskf.noise.unmodelled_density`; cruder).

Continuous covariance ``dP/dt = F P + P F' + G Q G'``; discrete ``Phi = expm(F T)``,
``Qd = int_0^T Phi(s) G Q G' Phi(s)' ds`` (Van Loan; the seed's "k2dS").

Filter modes (Hallingstad's table, feedback matrix ``S*``):

- ``"feedback"`` (TKF, ``S* = I`` at every measurement epoch): the estimated errors are fed back
  into the nominal state (position, velocity, attitude via ``exp``, biases) and reset to 0.
- ``"linearized"`` (LKF, ``S* = 0``): the nominal runs free (bias estimates never fed back) and
  the error estimate ``dx`` accumulates: ``dx^- = Phi dx^+``; output ``= nominal (+) dx``.
- ``"extended"`` (EKF, linearised about the current estimate): in this error-state form the
  nominal *is* the current estimate, so it coincides with ``"feedback"`` in every state and
  covariance. The one implementation difference: ``"extended"`` feeds the attitude back as the
  exact rotation ``exp(S(eps))`` after *every* epoch (also pure time updates, where ``dx = 0``,
  so nothing changes), ``"feedback"`` with the first-order quaternion ``[eps/2, 1]``
  normalised; the two differ by ``O(|eps|^3)``.

Covariance epochs: the mechanisation (:func:`phonenav.strapdown.nav_step`, RK4) runs at every
sample; the covariance is propagated every ``cov_step`` samples (default 20; ``Phi`` from the
interval means of ``R~``, ``S(R~ f^)`` (or ``R~ S(f^)``) and ``w^``) and, inside rests, every
``rest_step`` samples (default 10) where the updates happen, plus each rest's last and middle
sample and every aiding sample. Side errors on seeded boxes do not change between covariance
steps 1 and 20 (``benchmarks/bench_filter.py`` prints the table). Updates are scalar (whitened)
Joseph-form, ``P = (I - K h') P (I - K h')' + r K K'``, in ``O(n^2)`` each (``I - K h'`` is a
rank-one update), then symmetrised.

Measurements (``dz = z - h(nominal) = h' dx + w``):

- ZUPT, ``v = 0``: ``dz = -v~``, ``h = e_v``. ``sigma^2 = rest_velocity_sigma^2 + floor``:
  the true velocity of a resting phone (0 for a phone lying still; set it for a hand-held
  one, per rest with ``run_filter(..., zupt_sigma=...)``: the tremor each rest shows). The
  accelerometer white noise is in the process model, exactly as the mechanisation integrates it: the trapezoidal rule weighs both end samples of an interval of ``m`` samples
  by ``dt/2``, so the velocity increment has variance ``(m - 1/2) q_a^2 dt`` (used), and the
  end sample shared by two intervals is what a "white ZUPT noise ``q_a^2/(4 fs)``" would
  count a second time (its predicted innovation variance would be too large).
  ``floor = 0.01 q_a^2/(4 fs)`` only keeps ``P_vv`` positive definite.
- ZARU, ``w = 0``: ``dz = w~_k - b_g^ = db_g + n_g``, ``h = e_bg``; one gyro sample,
  ``sigma^2 = q_g^2 fs`` (white noise incl. quantisation at the sample rate).
- heading hold (optional): the yaw at each rest epoch equals the yaw at the rest's first epoch;
  ``dz = psi_ref - psi~``, ``h = e_z`` of ``eps`` (n) or ``R~[2, :]`` (b);
  ``sigma^2 = q_g^2 (t - t_ref) + heading_floor_sigma^2`` (the reference's own error is ignored).
- aiding hook: ``(k, H, y, R)`` with ``y = H [p, v, 0, b_a, b_g] + w``, whitened by ``chol(R)``.

Where the data say less than the noise model assumes (:mod:`~phonenav.eskf.events`): the
mechanisation's sampling error (what the straight line between samples misses where the input
changes within a few samples, from each sample's unresolved curvature ``m``, ``(dt/12)^2 m^2``;
``FilterConfig.sampling_error``, on by default)
is added to the covariance at every sample; ``run_filter(..., impacts=...)`` adds a velocity
step of unknown size at each impact (a clipped, barely sampled clack; position continuous),
and bridged drop-outs (``ImuData.bridged``) widen the covariance by an unknown input
deviation over the interpolated span. A state that goes
non-finite raises :class:`~phonenav.eskf.sanity.FilterDivergedError` naming the implausible
profile values (:mod:`~phonenav.eskf.sanity`).

Initialisation at the first rest: roll/pitch from its mean specific force, yaw 0 (the n frame's
heading is the phone's initial heading), ``p = v = 0``. Leveling with an accelerometer bias
tilts the estimate by ``eps_h = (1/g) e_z x (R~ b_a)``: ``P0`` carries exactly this correlation
(``P_eps,ba = J P_ba``, ``J = S(e_z) R~ / g`` on the horizontal rows) plus the mean's noise
``q_a^2 fs / n / g^2``: the unobservable tilt/bias combination is honest from the start.

RTS smoother (error-state form consistent with the feedback): with ``C_k = P_k^+ Phi' (P_{k+1}^-)^{-1}``,
``ds_k = dx_k^+ + C_k (ds_{k+1} + fb_{k+1} - Phi dx_k^+)`` (``fb`` = what was fed back at ``k+1``,
``ds`` relative to the nominal after feedback), ``P^s_k = P_k^+ + C_k (P^s_{k+1} - P_{k+1}^-) C_k'``,
and the cross-covariance of smoothed errors ``Cov(x_j, x_k) = C_j ... C_{k-1} P^s_k`` (j < k):
the backward pass keeps ``P^s`` at the corner epochs (middle sample of each rest) and the chain
products ``C_{c_m} ... C_{c_{m+1}-1}`` between consecutive corners, from which the joint corner
covariance (3K x 3K) is assembled. Between epochs the smoothed error is interpolated linearly.
Storage is per epoch (packed P^+, P^-, 22 segment means; Phi is recomputed in the backward
pass), never per sample: 1e6 samples take ~630 MB peak, filter and smoother ~1e6 samples/s.
"""


from .config import MODES, REST_UPDATES, FilterConfig
from .solution import FilterDiagnostics, FilterTiming, Solution
from .filter import ZUPT_FLOOR, run_filter
from .model import ATTITUDE_FRAMES, BIAS_MODELS, DISCRETIZATIONS, discretize, error_model
from .noise import bias_driving_density, bias_initial_sigma, unmodelled_density, white_density
from .sanity import FilterDivergedError
from .state import IBA, IBG, IE, IP, IV, NW, NX, EpochFlag, Mode

__all__ = [
    "ATTITUDE_FRAMES", "BIAS_MODELS", "DISCRETIZATIONS", "IBA", "IBG", "IE", "IP", "IV", "MODES", "NW",
    "NX", "REST_UPDATES", "ZUPT_FLOOR", "EpochFlag", "FilterConfig", "FilterDiagnostics", "FilterTiming", "FilterDivergedError", "Mode", "Solution",
    "bias_driving_density", "bias_initial_sigma", "discretize", "error_model", "run_filter",
    "unmodelled_density", "white_density",
]
