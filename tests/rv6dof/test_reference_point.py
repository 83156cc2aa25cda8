"""The motion must not depend on where the reference point o or the database's
moment point is put: the same vehicle, described about another point, flies
the same attitude history (docs/equations.md, "Moment transfer").

Before the transfer's sign was corrected, o at 0.80 m instead of 0.91 m
changed q by 175 % of its range.
"""

import copy
import json
import math

import numpy as np

from rv6dof.frames import dcm_nonrolling_to_inertial
from rv6dof.simulation import fly

from .helpers import EXAMPLE_AERO, example_model

LIGHT = {"m": 14.9843, "x_cm": -0.125, "Ixx": 0.5996, "I": 6.2341, "q0": 0.02, "r0": 0.01}
ATTITUDE = slice(3, 11)  # psi, theta, u, v, w, p_bar, q, r
TOLERANCE = 1e-4  # of each channel's range; the remaining difference is the speed of
# o against o' (omega x 0.11 m, ~1e-7 of V) entering the air data


def _fly(model, state0):
    return np.array(fly(state0, model, step=0.01, stop_altitude=245000 * 0.3048).states)


def _moved(values, shift):
    """The same vehicle about o' = o + shift n1 (shift m, + toward the nose): x_cm, I and
    the initial position and velocity of the new point transformed exactly."""
    moved = dict(values, reference_station=0.91 - shift, x_cm=values["x_cm"] - shift)
    i_cm = values["I"] - values["m"] * values["x_cm"] ** 2
    moved["I"] = i_cm + values["m"] * moved["x_cm"] ** 2
    return moved


def test_one_vehicle_about_two_reference_points_flies_one_attitude_history():
    base = dict(LIGHT, reference_station=0.91)
    model, state0 = example_model(**base)
    shift = 0.11
    moved_values = _moved(base, shift)
    model_moved, state_moved = example_model(**moved_values)
    # o' = o + shift n1: position C (shift, 0, 0), velocity + omega x (shift n1) = shift (0, r, -q).
    psi, theta, q, r = state0[3], state0[4], state0[9], state0[10]
    c = dcm_nonrolling_to_inertial(psi, theta)
    position = [state0[i] + c[i][0] * shift for i in range(3)]
    velocity = [state0[5], state0[6] + shift * r, state0[7] - shift * q]
    state_moved = tuple(position) + state0[3:5] + tuple(velocity) + state0[8:]
    a, b = _fly(model, state0), _fly(model_moved, state_moved)
    n = min(len(a), len(b))
    scale = np.ptp(a[:n, ATTITUDE], axis=0)
    worst = np.max(np.abs(a[:n, ATTITUDE] - b[:n, ATTITUDE]) / scale)
    assert worst < TOLERANCE, worst


def test_one_database_written_about_two_moment_points_flies_one_flight(tmp_path):
    data = json.loads(EXAMPLE_AERO.read_text(encoding="utf-8"))
    moved = copy.deepcopy(data)
    s_new, s_old = 0.0, data["reference"]["moment_station_m"]  # about the nose tip
    d = data["reference"]["length_m"]
    moved["reference"]["moment_station_m"] = s_new
    # C_m,new = C_m,old + C_N (s_new - s_old) / d
    moved["coefficients"]["C_m"] = [
        [c_m + c_n * (s_new - s_old) / d for c_m, c_n in zip(row_m, row_n, strict=True)]
        for row_m, row_n in zip(data["coefficients"]["C_m"], data["coefficients"]["C_N"], strict=True)]
    path = tmp_path / "about_nose.json"
    path.write_text(json.dumps(moved), encoding="utf-8")
    model_a, state0 = example_model(**LIGHT)
    model_b, _ = example_model(**LIGHT, aero_database=str(path))
    a, b = _fly(model_a, state0), _fly(model_b, state0)
    assert len(a) == len(b)
    scale = np.ptp(a, axis=0)
    assert np.max(np.abs(a - b) / scale) < TOLERANCE
    # and the centre of pressure does not move with the database's point
    coefficients_a = model_a.coefficients(math.radians(5.0), -1.0)
    coefficients_b = model_b.coefficients(math.radians(5.0), -1.0)
    x_cp_a = (coefficients_a[2] / coefficients_a[1] + model_a.moment_shift) * d
    x_cp_b = (coefficients_b[2] / coefficients_b[1] + model_b.moment_shift) * d
    assert abs(x_cp_a - x_cp_b) < 1e-9
