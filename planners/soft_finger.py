"""Paper 002 Sec. 3: soft pneumatic finger models (Shore hardness, bending, fingertip force, trajectory).

* eq. 1: Young's modulus from Shore hardness s, E (MPa) = 0.0981 (56 + 7.66 s) / (0.137505 (254 - 2.54 s)),
  which reproduces Table 1 (30 -> 1.1468, 50 -> 2.4661, 70 -> 5.5445 MPa).
* eqs. 2-4 (FEA) and 6-8 (experiment): bending angle alpha (deg) = slope P + offset, P in kPa.
* eqs. 9-11: fingertip force F (N) = slope P + offset.
* eq. 12: the bent finger is a circular arc of length s and central angle phi; the tip is at
  x = -l sin(phi/2), y = -l cos(phi/2), l = 2 R sin(phi/2), R = s / phi (root frame, y tangent to the arc).
Tables 2-4 (correlation R and standard deviation S of the fits) need the paper's raw measurements, which
it does not publish; they are kept here as reference rows only.
"""

from __future__ import annotations

import math

import numpy as np

from graspprim.planners.errors import PlannerParamsError

TABLE1_E_MPA = {30: 1.1468, 50: 2.4661, 70: 5.5445}
BENDING_FEA = {30: (1.87166, 4.06845), 50: (0.97143, 1.67474), 70: (0.51338, 1.105)}  # eqs. 2-4
BENDING_EXPERIMENT = {30: (3.13366, 3.08763), 50: (2.21799, -5.29767), 70: (1.82175, -4.89558)}  # eqs. 6-8
FINGERTIP_FORCE = {30: (0.00926, -0.06067), 50: (0.00857, -0.05857), 70: (0.00825, -0.0875)}  # eqs. 9-11
TABLE2_FEA_FIT = {30: (0.99742, 5.04313), 50: (0.99972, 0.9667), 70: (0.99968, 0.545)}  # (R, S)
TABLE3_EXPERIMENT_FIT = {30: (0.99437, 9.07033), 50: (0.99387, 9.1398), 70: (0.99489, 6.85057)}
TABLE4_FORCE_FIT = {30: (0.99944, 0.00647), 50: (0.99889, 0.00956), 70: (0.99596, 0.01969)}
FINGER_LENGTH_M = 0.088  # total finger length (Sec. 2.3)
PRESSURE_RANGE_KPA = (0.0, 120.0)  # PCU-SMN controller range


def _check_shore(shore: int, table: dict) -> tuple[float, float]:
    if shore not in table:
        raise PlannerParamsError(f"shore must be one of {sorted(table)} for this fit, got {shore!r}")
    return table[shore]


def _check_pressure(pressure_kpa: float) -> float:
    lo, hi = PRESSURE_RANGE_KPA
    if not lo <= pressure_kpa <= hi:
        raise PlannerParamsError(f"pressure_kpa must lie in [{lo:g}, {hi:g}] kPa, got {pressure_kpa:g}")
    return float(pressure_kpa)


def young_modulus_mpa(shore: float) -> float:
    """Young's modulus (MPa) from Shore A hardness ``shore`` in [0, 99], eq. 1."""
    if not 0.0 <= shore < 100.0:
        raise PlannerParamsError(f"shore must lie in [0, 100), got {shore}")
    return 0.0981 * (56.0 + 7.66 * shore) / (0.137505 * (254.0 - 2.54 * shore))


def bending_angle_deg(shore: int, pressure_kpa: float, source: str = "experiment") -> float:
    """Bending angle alpha (deg) at pressure P (kPa): ``source`` "fea" (eqs. 2-4) or "experiment" (eqs. 6-8)."""
    if source not in ("fea", "experiment"):
        raise PlannerParamsError(f"source must be one of ['fea', 'experiment'], got {source!r}")
    slope, offset = _check_shore(shore, BENDING_FEA if source == "fea" else BENDING_EXPERIMENT)
    return slope * _check_pressure(pressure_kpa) + offset


def fingertip_force_n(shore: int, pressure_kpa: float) -> float:
    """Fingertip force F (N) at pressure P (kPa), eqs. 9-11 (clipped at 0 below the fit's zero crossing)."""
    slope, offset = _check_shore(shore, FINGERTIP_FORCE)
    return max(slope * _check_pressure(pressure_kpa) + offset, 0.0)


def fingertip_position(phi_rad: np.ndarray | float, arc_length_m: float = FINGER_LENGTH_M) -> np.ndarray:
    """Fingertip (x, y) (m) of a finger bent into an arc of central angle phi (rad), eq. 12; shape (..., 2)."""
    phi = np.asarray(phi_rad, dtype=np.float64)
    if np.any(phi < 0) or np.any(phi > 2 * math.pi):
        raise PlannerParamsError("phi must lie in [0, 2 pi] rad")
    safe = np.where(phi < 1e-9, 1e-9, phi)
    R = arc_length_m / safe
    chord = 2.0 * R * np.sin(safe / 2.0)
    return np.stack([-chord * np.sin(safe / 2.0), -chord * np.cos(safe / 2.0)], axis=-1)


def tip_trajectory(arc_length_m: float = FINGER_LENGTH_M, n: int = 181) -> np.ndarray:
    """Fingertip track (n, 2) (m) for phi from 0 to pi, as in Fig. 10."""
    return fingertip_position(np.linspace(0.0, math.pi, n), arc_length_m)


def soft_finger_tables(pressures_kpa=(0, 20, 40, 60, 80, 100)) -> dict:
    """Tables 1-4 and the model curves at ``pressures_kpa``, as one JSON-ready dict."""
    rows = {}
    for shore in (30, 50, 70):
        rows[str(shore)] = {
            "young_mpa": young_modulus_mpa(shore),
            "young_mpa_paper": TABLE1_E_MPA[shore],
            "bending_fea_deg": [bending_angle_deg(shore, p, "fea") for p in pressures_kpa],
            "bending_experiment_deg": [bending_angle_deg(shore, p) for p in pressures_kpa],
            "fingertip_force_n": [fingertip_force_n(shore, p) for p in pressures_kpa],
            "tip_xy_m": [fingertip_position(min(math.radians(max(bending_angle_deg(shore, p), 0.0)), math.pi))
                         .tolist() for p in pressures_kpa],
            "table2_fea_fit_R_S": TABLE2_FEA_FIT[shore],
            "table3_experiment_fit_R_S": TABLE3_EXPERIMENT_FIT[shore],
            "table4_force_fit_R_S": TABLE4_FORCE_FIT[shore],
        }
    return {"pressures_kpa": list(pressures_kpa), "shore": rows,
            "note": "Tables 2-4 are the paper's fit statistics (raw data unpublished); reference rows only."}


def plot_soft_finger(out_dir) -> list:
    """Bending angle and fingertip force vs pressure (Figs. 6d, 7d, 8b) and the tip track (Fig. 10)."""
    from graspprim.planners.plotting import pyplot, save

    plt = pyplot()
    P = np.linspace(0.0, 100.0, 51)
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.3))
    for shore in (30, 50, 70):
        axes[0].plot(P, [bending_angle_deg(shore, p, "fea") for p in P], "--", label=f"FEA {shore}A")
        axes[0].plot(P, [bending_angle_deg(shore, p) for p in P], label=f"exp {shore}A")
        axes[1].plot(P, [fingertip_force_n(shore, p) for p in P], label=f"{shore}A")
    axes[0].set(xlabel="P (kPa)", ylabel="bending angle (deg)")
    axes[1].set(xlabel="P (kPa)", ylabel="fingertip force (N)")
    tr = tip_trajectory() * 1000
    axes[2].plot(tr[:, 0], tr[:, 1])
    axes[2].set(xlabel="x (mm)", ylabel="y (mm)", title="tip track, phi 0..pi")
    axes[2].set_aspect("equal")
    for ax in axes[:2]:
        ax.legend(fontsize=7)
    return [save(fig, out_dir, "soft_finger.png")]
