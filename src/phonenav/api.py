"""The public functions that take a recording as a path or as data: :func:`characterize`,
:func:`calibrate` and :func:`track` (:func:`phonenav.measure.measure` does the same itself).

A ``source`` is an :class:`~phonenav.data.ImuData`, or a path (``str``, ``bytes`` or
``os.PathLike``: a folder, a ``.zip`` or a CSV/JSON file, format detected) read with
:func:`phonenav.io.read_recording` and ``read`` (:class:`phonenav.io.ReadOptions`).
"""

from __future__ import annotations

from .data import ImuData

#: Time steps up to this long (s) are not gaps for a walk: the filter integrates across them
#: (an 18 ms drop-out moves a foot by < 3 cm, within the stride's own uncertainty).
TRACK_MAX_GAP_S = 0.05


def _imu(source, read, **defaults) -> ImuData:
    """``source`` as ImuData: itself, or the recording at that path read with ``read`` (its unset
    fields from ``defaults``)."""
    if isinstance(source, ImuData):
        return source
    from .io import ReadOptions, read_recording

    if isinstance(read, dict):
        read = ReadOptions(**read)
    options = read or ReadOptions()
    fill = {k: v for k, v in defaults.items() if getattr(options, k) is None}
    return read_recording(source, options.with_(**fill) if fill else options)


def characterize(source, g: float | None = None, *, read=None, **kwargs):
    """Static characterisation of a phone lying still (:func:`phonenav.characterize.static.characterize`).

    Args:
        source: ImuData or a recording path; a path's export with two gyro files is read with the
            uncalibrated one (``read.gyro`` unset: ``"raw"``), as ``phonenav characterize`` does.
        g: local gravity, m/s^2 (None: 9.8062, latitude unknown).
        read: :class:`phonenav.io.ReadOptions` (or a dict of its fields) for a path.
        **kwargs: ``taus``, ``check``, ``config`` of the underlying function.

    Returns:
        :class:`~phonenav.characterize.Characterization` (``to_dict()``, ``to_json()``, ``to_profile()``).
    """
    from .characterize import characterize as run

    return run(_imu(source, read, gyro="raw"), g=g, **kwargs)


def calibrate(source, g: float | None = None, *, read=None, **kwargs):
    """Multi-position calibration (:func:`phonenav.characterize.calibrate_multiposition`).

    Args:
        source: ImuData or a recording path (rests in >= 6 orientations).
        g: local gravity, m/s^2 (None: 9.8062 +- 0.026, latitude unknown).
        read: :class:`phonenav.io.ReadOptions` (or a dict of its fields) for a path.
        **kwargs: ``min_rest_s``, ``model``, ``g_sigma``, ``time_offset`` of the underlying function.

    Returns:
        :class:`~phonenav.characterize.Calibration` (``to_dict()``, ``to_json()``, ``to_profile()``).
    """
    from .characterize import calibrate_multiposition

    return calibrate_multiposition(_imu(source, read), g=g, **kwargs)


def track(source, mount: str = "foot", profile=None, config=None, *, read=None):
    """Track a walk or a path with stops (:func:`phonenav.track.track`).

    Args:
        source: ImuData or a recording path; a path is read with time steps up to
            :data:`TRACK_MAX_GAP_S` bridged (``read.max_gap`` unset), as ``phonenav track`` does.
        mount: ``foot``, ``hand`` or ``table``.
        profile: a :class:`~phonenav.imu.SensorProfile`, a preset name, or None (the mount's default).
        config: :class:`phonenav.track.TrackConfig`.
        read: :class:`phonenav.io.ReadOptions` (or a dict of its fields) for a path.

    Returns:
        :class:`phonenav.track.TrackResult` (``to_dict()``, ``to_json()``).
    """
    from .track import track as run

    if isinstance(profile, str):
        from .imu import preset

        profile = preset(profile)
    return run(_imu(source, read, max_gap=TRACK_MAX_GAP_S), mount, profile, config)


__all__ = ["characterize", "calibrate", "track", "TRACK_MAX_GAP_S"]
