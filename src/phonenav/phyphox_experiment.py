"""phonenav's phyphox experiment: the accelerometer WITH gravity and the gyroscope, for measuring.

A phyphox experiment is an XML file (``.phyphox``, phyphox wiki "Phyphox file format"): data
containers (buffers), sensor inputs writing into them, views shown on the phone, and export sets
(each becomes ``<set name>.csv`` in the exported zip). This one records

- the ``accelerometer`` sensor (specific force ``f = a - g`` in the phone's axes, m/s^2: it reads
  +9.81 on z lying still screen up; NOT ``linear_acceleration``, which has gravity removed) into
  :data:`ACCEL_BUFFERS`, and
- the ``gyroscope`` (rad/s, phone axes) into :data:`GYRO_BUFFERS`,

each at ``rate_hz`` (phyphox's ``rate`` attribute: the latest reading is taken at that rate), shows
the measuring instructions on the phone, and exports the sets ``Accelerometer`` and ``Gyroscope``
with the column names of phyphox's own Android "simple experiment" (``Time (s)``,
``Acceleration x (m/s^2)``, ..., ``Gyroscope x (rad/s)``, ...), the layout phonenav's phyphox reader
reads. ``phonenav record`` reads the same buffers live over phyphox's remote interface.

No file I/O here: :func:`experiment_xml` returns the text; the CLI writes it.
"""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from .io.phyphox_remote import DEFAULT_BUFFERS

#: Buffer names (time, x, y, z) the experiment fills; the same names as phyphox's simple experiment.
ACCEL_BUFFERS = DEFAULT_BUFFERS["accel"]
GYRO_BUFFERS = DEFAULT_BUFFERS["gyro"]

#: Export set name -> column names (time, x, y, z), as the phyphox reader expects them.
EXPORT_COLUMNS = {
    "Accelerometer": ("Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)", "Acceleration z (m/s^2)"),
    "Gyroscope": ("Time (s)", "Gyroscope x (rad/s)", "Gyroscope y (rad/s)", "Gyroscope z (rad/s)"),
}

#: phyphox file format version written (1.14 = phyphox 1.1.10: the ``rate`` behaviour used here).
FILE_FORMAT = "1.14"

TITLE = "phonenav: measure an object"

#: Lowest and highest sensor rate accepted, Hz (phones deliver up to ~500 Hz).
MIN_RATE_HZ = 20.0
MAX_RATE_HZ = 500.0

INSTRUCTIONS = (
    "Start phyphox's remote access (menu: Allow remote access) and run on the computer: "
    "phonenav record --phyphox ADDRESS --shape box (ADDRESS as shown at the bottom of this screen).",
    "The computer starts the measurement and tells you what to do. Or press play here yourself.",
    "Lay the phone screen up on corner A and hold it still for about 2 s.",
    "Slide it along the edge to corner B, hold still 2 s; then C, D and back to A (rectangle).",
    "For a box, then go straight down the vertical edge to the floor corner below A and hold still 2 s.",
    "Keep the phone pointing the same way and the same point of the phone on each corner.",
)


def _check_rate(rate_hz: float) -> None:
    if not MIN_RATE_HZ <= rate_hz <= MAX_RATE_HZ:
        raise ValueError(f"rate {rate_hz:g} Hz: choose {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz")


def _sensor(kind: str, names: tuple[str, ...], rate_hz: float) -> str:
    t, x, y, z = names
    return (f'        <sensor type="{kind}" rate="{rate_hz:g}">\n'
            f'            <output component="x">{x}</output>\n'
            f'            <output component="y">{y}</output>\n'
            f'            <output component="z">{z}</output>\n'
            f'            <output component="t">{t}</output>\n'
            '        </sensor>\n')


def _graph(label: str, unit: str, t: str, v: str, color: str) -> str:
    return (f'            <graph label={quoteattr(label)} labelX="t (s)" labelY={quoteattr(unit)} '
            f'partialUpdate="true" color="{color}">\n'
            f'                <input axis="x">{t}</input>\n'
            f'                <input axis="y">{v}</input>\n'
            '            </graph>\n')


def _export_set(name: str, names: tuple[str, ...]) -> str:
    rows = "".join(f'            <data name={quoteattr(col)}>{buf}</data>\n'
                   for col, buf in zip(EXPORT_COLUMNS[name], names))
    return f'        <set name="{name}">\n{rows}        </set>\n'


def experiment_xml(rate_hz: float = 100.0) -> str:
    """The phyphox experiment (XML text) recording accelerometer-with-g and gyroscope at ``rate_hz``.

    Args:
        rate_hz: sampling rate asked of both sensors, Hz (20 to 500); phyphox takes the latest
            reading every ``1/rate_hz`` s.

    Returns:
        The ``.phyphox`` file's text (UTF-8, ends with a newline).

    Raises:
        ValueError: for a rate outside 20-500 Hz.
    """
    rate_hz = float(rate_hz)
    _check_rate(rate_hz)
    containers = "".join(f'        <container size="0">{b}</container>\n' for b in ACCEL_BUFFERS + GYRO_BUFFERS)
    info = "".join(f'            <info label={quoteattr(text)} />\n' for text in INSTRUCTIONS)
    ta, ax, ay, az = ACCEL_BUFFERS
    tg, gx, gy, gz = GYRO_BUFFERS
    description = (f"Records the accelerometer WITH gravity and the gyroscope at {rate_hz:g} Hz for phonenav "
                   "(measuring an object by resting the phone on its corners). Use it with "
                   "'phonenav record' over the remote access, or export the data as CSV and run "
                   "'phonenav measure' on the zip.")
    return (
        f'<phyphox version="{FILE_FORMAT}" locale="en">\n'
        f'    <title>{escape(TITLE)}</title>\n'
        '    <category>phonenav</category>\n'
        '    <icon format="string">PN</icon>\n'
        f'    <description>{escape(description)}</description>\n'
        '    <link label="x / y / z">http://phyphox.org/sensors/</link>\n'
        '    <data-containers>\n'
        f'{containers}'
        '    </data-containers>\n'
        '    <input>\n'
        f'{_sensor("accelerometer", ACCEL_BUFFERS, rate_hz)}'
        f'{_sensor("gyroscope", GYRO_BUFFERS, rate_hz)}'
        '    </input>\n'
        '    <views>\n'
        '        <view label="Measure">\n'
        f'{info}'
        f'{_graph("Acceleration z (with g)", "a (m/s²)", ta, az, "ff6060")}'
        f'{_graph("Gyroscope z", "ω (rad/s)", tg, gz, "40a0ff")}'
        '        </view>\n'
        '        <view label="Raw data">\n'
        f'{_graph("Acceleration x", "a (m/s²)", ta, ax, "ff7e22")}'
        f'{_graph("Acceleration y", "a (m/s²)", ta, ay, "ffff00")}'
        f'{_graph("Acceleration z", "a (m/s²)", ta, az, "ff6060")}'
        f'{_graph("Gyroscope x", "ω (rad/s)", tg, gx, "ff7e22")}'
        f'{_graph("Gyroscope y", "ω (rad/s)", tg, gy, "ffff00")}'
        f'{_graph("Gyroscope z", "ω (rad/s)", tg, gz, "40a0ff")}'
        '        </view>\n'
        '    </views>\n'
        '    <export>\n'
        f'{_export_set("Accelerometer", ACCEL_BUFFERS)}'
        f'{_export_set("Gyroscope", GYRO_BUFFERS)}'
        '    </export>\n'
        '</phyphox>\n'
    )


__all__ = ["ACCEL_BUFFERS", "GYRO_BUFFERS", "EXPORT_COLUMNS", "INSTRUCTIONS", "experiment_xml"]
