"""Rules of the house checked over ``src/``: function length, numeric module globals."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "phonenav"

#: Longest function body, lines (decorators included): a numba kernel may run longer (one
#: compiled loop; splitting it costs the inlined helpers' signatures).
MAX_LINES = 100
MAX_KERNEL_LINES = 150

#: Functions allowed over the limit, ``module path: {name: reason}``; none may grow past its entry.
LONG_FUNCTIONS = {
    "eskf/forward.py": {"forward": (234, "the forward kernel in named njit steps ran 25-30 % slower "
                                         "(bench_filter), so it stays one loop until a split keeps its speed")},
    "walk.py": {"foot_walk": (164, "the walk simulator; owned by the tracking work this round, split pending")},
    "track.py": {"track": (115, "the walk's passes (stances, noise, monitor); owned by the tracking work this "
                                "round, split pending")},
    "imu/model.py": {"simulate": (144, "the sensor model applied in its physical order (truth, lever arm, "
                                          "misalignment, scale, bias, noise, quantisation); split pending")},
    "characterize/allan.py": {"allan_fit": (142, "one least-squares fit of the Allan terms with its "
                                                  "diagnostics; split pending")},
    "characterize/static.py": {"characterize": (133, "the static characterisation's sequence; split pending")},
    "characterize/calibration.py": {"calibrate_multiposition": (128, "one multi-position calibration "
                                                                      "solve; split pending")},
}


def _functions():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                start = min([node.lineno] + [d.lineno for d in node.decorator_list])
                kernel = any("jit" in ast.unparse(d) for d in node.decorator_list)
                yield rel, node.name, node.end_lineno - start + 1, kernel


def test_no_function_is_too_long():
    over = []
    for rel, name, n, kernel in _functions():
        limit = MAX_KERNEL_LINES if kernel else MAX_LINES
        allowed = LONG_FUNCTIONS.get(rel, {}).get(name)
        if n > (max(limit, allowed[0]) if allowed else limit):
            over.append(f"{rel}:{name} {n} lines (limit {limit}{'' if not allowed else f', allowed {allowed[0]}'})")
    assert not over, "functions over the length limit (split them into named steps):\n" + "\n".join(over)


#: Numeric module globals allowed in ``src/``, ``module:NAME``, by kind. Every other number a
#: module decides with is a policy and belongs in a validated config (RestConfig, FilterConfig,
#: MeasureConfig, LiveConfig, ...); a new module global fails :func:`test_no_new_numeric_globals`.
GLOBALS = {
    # physical constants and unit conversions
    "physical": """
        frames.py:GRAVITY frames.py:WGS84_GAMMA_E frames.py:WGS84_K frames.py:WGS84_E2 frames.py:WGS84_A
        frames.py:WGS84_F frames.py:WGS84_M units.py:G0 units.py:HOUR units.py:SQRT_HOUR units.py:EARTH_RATE
    """,
    # the error state's layout
    "layout": """
        eskf/state.py:NX eskf/state.py:NW eskf/state.py:NSEG
    """,
    # numerical floors, tolerances and the constants of a derivation (no behaviour to choose)
    "numerical": """
        characterize/allan.py:GM_PEAK characterize/allan.py:GM_PEAK_X eskf/filter.py:ZUPT_FLOOR
        eskf/forward.py:NOISE_SHARE eskf/initial.py:VELOCITY_SIGMA_FLOOR eskf/linalg.py:PIVOT_FLOOR
        eskf/noise.py:ACCEL_WHITE_FLOOR eskf/noise.py:GYRO_WHITE_FLOOR eskf/noise.py:ACCEL_BIAS_DRIVE_FLOOR
        eskf/noise.py:GYRO_BIAS_DRIVE_FLOOR eskf/noise.py:ACCEL_BIAS_SIGMA_FLOOR
        eskf/noise.py:GYRO_BIAS_SIGMA_FLOOR frames.py:GIMBAL_LOCK_TOL frames.py:EULER_RATE_MIN_COS
        imu/model.py:MIN_INTERVAL_FRACTION imu/model.py:IMPACT_SUBSAMPLES imu/model.py:MEAN_NODES
        imu/model.py:MEAN_SUBPIECES rests/onset.py:AR_SAMPLES strapdown.py:ENO_RATIO
    """,
    # resource and input limits against hostile or broken input (sizes, counts, buffers, ports)
    "limits": """
        cli/accuracy.py:BYTES_PER_RUN cli/characterize.py:CELL cli/phyphox_experiment.py:SERVE_PORT
        cli/simulate.py:MAX_SIZE_M cli/simulate.py:MAX_STILL_MINUTES data.py:QUOTE_CHARS
        io/align.py:MAX_BRIDGED_GAPS io/align.py:MAX_BRIDGED_FRACTION io/consistency.py:BATCH_VALUES
        io/consistency.py:MAX_RESTS io/files.py:MAX_MEMBER_BYTES io/files.py:MAX_TOTAL_BYTES
        io/files.py:MAX_RATIO io/files.py:RATIO_MIN_BYTES io/files.py:HEAD_BYTES io/files.py:MAX_FILES
        io/paths.py:_MAX_FOLDER_FILES io/phyphox_http.py:DEFAULT_PORT io/phyphox_http.py:MAX_ANSWER_BYTES
        io/phyphox_http.py:MAX_HEADER_BYTES io/phyphox_http.py:QUOTE_CHARS io/phyphox_remote.py:MAX_SAMPLES
        io/profile.py:MAX_JSON_BYTES io/profile.py:MAX_JSON_DEPTH io/sensor_units.py:BLOCK_ROWS
        io/sljson.py:CHUNK_ROWS io/sljson.py:READ_BYTES io/tablebytes.py:KEEP_TEXT_BYTES
        io/tablebytes.py:RELEASE_BYTES io/tablebytes.py:_SCAN_BYTES io/tablebytes.py:PART_BYTES
        io/tablebytes.py:MIXED_CHUNK_ROWS io/tablebytes.py:NUMERIC_CHUNK_ROWS
        io/writers.py:_HEADER_MAX_CHARS cli/common.py:HASH_CHUNK jsonout.py:REPR_MAX_ITEMS io/writers.py:_META_MAX_CHARS io/ximu.py:MAX_RATE_CODE
        io/xsens.py:TICK_HZ io/xsens.py:HEAD_LINES
    """,
    # plausibility bounds of a phone's sensors and of a profile
    "plausible": """
        sensors/profiles.py:MAX_OFFSET_PRIOR_S sensors/profiles.py:MAX_LEVER_ARM_M sensors/profiles.py:MAX_TIMING_JITTER
        io/align.py:MAX_ACCEL_SI io/align.py:MAX_GYRO_SI io/options.py:MAX_RATE_HZ
        io/options.py:MAX_GAP_BRIDGE_S phyphox_experiment.py:MIN_RATE_HZ phyphox_experiment.py:MAX_RATE_HZ
        rests/noise.py:MAX_ACCEL_DENSITY
    """,
    # the definition of a simulation or study (a hand, a walk, a split), not a run-time policy
    "design": """
        accuracy/budget.py:BUDGET_TILT_DEG accuracy/families.py:HELD_OUT_SEED
        accuracy/families.py:LOWPASS_MAX_FRACTION accuracy/families.py:BASE_RATE_HZ
        accuracy/families.py:MIXTURE_MIN_PARTS accuracy/families.py:PRIOR_DRAWS cli/seed.py:DEFAULT_SEED
        cli/seed.py:RUNS cli/seed.py:RATE_HZ imu/stream.py:DROPOUT_MARGIN_S
        imu/stream.py:MAX_LOWPASS_ORDER motion/scenes.py:SEED_SIDE motion/styles.py:TURN_DEG
        motion/styles.py:YAWDRIFT_EXCURSION_DEG motion/styles.py:PAUSE_OVERLAP
        motion/styles.py:PAUSE_STRETCH motion/styles.py:SUB_MOVEMENT_SHAPE
        motion/styles.py:WANDER_UNDERSHOOT_P motion/styles.py:WANDER_EDGE seed_experiments.py:SIDE
        walk.py:FOOT_SWING_NOISE walk.py:FOOT_GYRO_SCALE_SIGMA walk.py:FOOT_GYRO_MISALIGNMENT_SIGMA
    """,
    # policy still a module global, to move into its module's config: the walk (track, trackcheck, stance), time alignment and geometry, the readers' heuristics (io), the recorder's waits (live.Recorder), the profile's prior (calibration, eskf.noise)
    "pending": """
        sensors/calibration.py:OFFSET_SESSION_SIGMA_S cli/measure.py:PROGRESS_MIN_S
        live.py:TAIL_S live.py:CONNECT_TRIES live.py:START_GRACE_S
        live.py:NOT_MEASURING_S live.py:STOP_WAIT_S api.py:TRACK_MAX_GAP_S
        cli/track.py:MAX_ZUPT_SPEED eskf/noise.py:MOVE_CORRELATION_S geometry.py:FIT_WARN_QUANTILE
        geometry.py:MIN_SIDE_M io/consistency.py:BLOCK_S io/consistency.py:STILL_RATE
        io/consistency.py:STILL_DEVIATION io/consistency.py:MIN_REST_S io/consistency.py:STILL_BLOCKS
        io/consistency.py:MIN_PAIRS io/consistency.py:MAX_BEST_RAD io/consistency.py:MIN_WRONG_RAD
        io/consistency.py:MIN_WRONG_UNIT_RAD io/consistency.py:MIN_RATIO io/consistency.py:MAX_SEGMENT_S
        io/consistency.py:SPAN_TOLERANCE io/counters.py:REGULAR_MIN_FRACTION io/counters.py:RESIDUAL_WINDOW
        io/counters.py:LOST_MIN_STEPS io/counters.py:DEDICATED_MIN_FRACTION
        io/phyphox_remote.py:CLOCK_BACK_S io/phyphox_remote.py:STALL_PROBE_S
        io/phyphox_remote.py:PROBE_TOLERANCE_S io/sensor_units.py:TILT_MIN_RAD
        io/timing.py:CLUMP_MEDIAN_RATIO io/timing.py:CLUMP_MAX_RESIDUAL_S io/timing.py:CLUMP_RESIDUAL_JUMPS
        io/timing.py:CLUMP_MIN_SAMPLES io/xsens.py:RATE_MISMATCH stance.py:SHOE_SIGMA_ACCEL
        timealign.py:POLY_DEGREE timealign.py:SEARCH_S timealign.py:GRID_STEP_S timealign.py:MAX_SIGMA_S
        timealign.py:MAX_MOVES track.py:FIRST_PASS_SIGMA track.py:ZUPT_SPACING_S track.py:LEVEL_STEP_M
        track.py:MIN_STANCES track.py:MIN_SEPARATION track.py:MAX_SWING_S track.py:STILL_POINT_SIGMA_M
        track.py:NOISE_PASSES track.py:MONITOR_PASSES trackcheck.py:SWING_ERROR_MPS
        trackcheck.py:SWING_ERROR_SHARE trackcheck.py:MAX_RATE trackcheck.py:MAX_TILT_DEG
        trackcheck.py:STANCE_CORRELATION_S trackcheck.py:MIN_WINDOW
    """,
}


def _numeric(value: ast.expr) -> bool:
    """A number, or arithmetic of numbers only (``1 << 20``, ``5.93 / 144.0``)."""
    nodes = list(ast.walk(value))
    if not all(isinstance(n, (ast.Constant, ast.BinOp, ast.UnaryOp, ast.operator, ast.unaryop)) for n in nodes):
        return False
    consts = [n.value for n in nodes if isinstance(n, ast.Constant)]
    return bool(consts) and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in consts)


def _numeric_globals():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.Assign):
                names, value = [t.id for t in node.targets if isinstance(t, ast.Name)], node.value
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
                names, value = [node.target.id], node.value
            else:
                continue
            if _numeric(value):
                yield from (f"{rel}:{n}" for n in names)


def test_no_new_numeric_globals():
    allowed = {e for v in GLOBALS.values() for e in v.split()}
    new = [g for g in _numeric_globals() if g not in allowed]
    assert not new, ("new numeric module globals (a policy number goes into its config, validated there; a "
                     "physical constant or limit goes into GLOBALS with its kind):\n" + "\n".join(new))


def test_the_moved_policy_stays_in_its_config():
    """The rest and live policy lives in RestConfig / LiveConfig, validated."""
    import pytest

    from phonenav.live import LiveConfig
    from phonenav.rests import RestConfig

    recorder = {"live.py:" + n for n in ("TAIL_S", "CONNECT_TRIES", "START_GRACE_S", "NOT_MEASURING_S", "STOP_WAIT_S")}
    assert not [g for g in _numeric_globals() if g.startswith(("rests/post", "rests/impacts", "rests/handheld",
                                                                 "rests/result", "live.py", "gates.py"))
                and g not in recorder]
    for bad in ({"margin_s": -0.1}, {"impact_g": 0.0}, {"tremor_band_hz": (15.0, 2.0)}, {"settle_samples": 0},
                {"low_confidence": 1.5}):
        with pytest.raises(ValueError):
            RestConfig(**bad)
    with pytest.raises(ValueError):
        LiveConfig(target_rest_s=float("nan"))
