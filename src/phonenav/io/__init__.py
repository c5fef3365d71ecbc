"""Reading and writing recordings, profiles and results: the only package (with the CLI) that touches files.

Readers turn phone logger exports into :class:`~phonenav.data.ImuData` in SI: specific force WITH
gravity in m/s^2 on the Android axes (x right, y up, z out of the screen), angular rate in rad/s,
time in s. One module per format family, one registry (:mod:`phonenav.io.registry`):

==================  =======================================================================
module              job
==================  =======================================================================
``registry``        the table of readers; detection, ``--format``, :func:`read_recording`
``phyphox``         phyphox zip/folder (Accelerometer.csv + Gyroscope.csv, five CSV variants)
``sensorlogger``    Sensor Logger CSVs, JSON and SQLite exports
``sljson``          Sensor Logger's JSON export, read as a stream
``persensor``       one file per sensor: MATLAB Mobile, ms-epoch loggers, research-logger .txt
``tables``          one CSV with all channels: AndroSensor, Physics Toolbox, unit-labelled generic
``native``          phonenav's own CSV (JSON header line)
``xsens``           Xsens MT Manager text exports (PacketCounter / SampleTimeFine, Acc_*, Gyr_*)
``ximu``            x-IMU GUI CSVs (Packet number, rate from PREFIX_Registers.csv)
``files``           the input's files (folder/zip/paths) with the limits against hostile files
``options``         :class:`ReadOptions`
``table``           delimited text parsing (delimiter, decimal comma, preamble, truncated rows)
``tablebytes``      the same tables parsed from the file's bytes in pieces (no list of lines)
``columns``         column names -> sensor role, axis, unit
``timebase``        time columns -> s (exact integer ticks, date text)
``counters``        sample/packet counters as a time base (wrap-around, lost packets, interleaved counters)
``streams``         one sensor stream and its cleaning (padding, duplicates, repeated stamps)
``sensor_units``    accelerometer/gyro units -> SI, checked against gravity
``consistency``     accelerometer vs gyro: axes and gyro unit from the rests, time units of the streams
``align``           gaps, bridging, re-timing, one clock for both streams, the ImuData
``writers``         :func:`write_recording` (phonenav, phyphox, Sensor Logger layouts)
``profile``         :func:`jsonable`, :func:`write_json`, profiles, truth
``paths``           :func:`check_output`: never write over what was read
``phyphox_remote``  phyphox's remote-access REST client: incremental reads of a running experiment
==================  =======================================================================
"""

from __future__ import annotations

from ..data import ImuData, Notice, RecordingError
from .options import ReadOptions
from .profile import jsonable, read_json, read_profile, read_truth, resolve_profile, write_json, write_profile, write_truth
from .registry import FORMATS, READERS, detect, read_recording
from .writers import write_recording

__all__ = ["FORMATS", "READERS", "ImuData", "Notice", "ReadOptions", "RecordingError", "detect", "jsonable",
           "read_json", "read_profile", "read_recording", "read_truth", "resolve_profile", "write_json", "write_profile",
           "write_recording", "write_truth"]
