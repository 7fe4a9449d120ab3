"""The ISO/TS 15066 protective separation distance a run implies, beside the distance it kept.

Speed and separation monitoring (ISO/TS 15066 §5.5.4) keeps the human at least
S_p = S_h + S_r + S_s + C + Z_d + Z_r from the robot, with, at the moment the robot starts to
stop (here: the trigger):

- S_h = v_h·(T_r + T_s): the human's approach while the robot reacts and stops, v_h the speed
  bound of the moving obstacles the safety layer is told (motion.speed_bound; ISO 13855's
  1.6 m/s walking), T_r the reaction time (the compensated latency and one control period,
  distance/rows.py), T_s the run's measured braking time (trigger to rest, or to the hold's
  latch if sooner: with noise the held arm dithers above rest_velocity);
- S_r = v_r·T_r: the robot's travel during the reaction time, v_r the flange's speed at the
  trigger (not the fastest point of the arm: an approximation);
- S_s: the robot's stopping distance, the flange's path from the trigger to rest (measured);
- C: the intrusion distance of a sensor's detection capability, 0: the obstacles' geometry is
  measured directly; Z_d: the human's position uncertainty, 0: their pose is exact in
  simulation; Z_r: the robot's position uncertainty, the trigger's noise margin.

`bounded` mode is this check along the predicted path rather than for the worst direction:
each predicted configuration at t_i is compared with the human grown by v_h·(t_i + T_r), which
at the rest pose (t_i = T_s) is S_h; S_r and S_s are the path itself, Z_r the noise margin.
"""

from __future__ import annotations

import numpy as np

from drake_brake.layer.parts import reaction_times
from drake_brake.scenario import Scenario


def moving_obstacles(scenario: Scenario) -> list:
    return [o for o in scenario.scene.obstacles if o.moves()]


def separation_summary(
    scenario: Scenario,
    *,
    t: np.ndarray,
    ee: np.ndarray,
    distance: np.ndarray,
    trigger_time: float | None,
    stop_time: float | None,
    noise_margin: float,
) -> dict:
    """{"separation": {...}} for a run with moving obstacles ({} without): the terms above, m
    and s, and the distance kept (the true distance at the trigger, and its minimum after)."""
    moving = moving_obstacles(scenario)
    if not moving:
        return {}
    v_h = max(o.speed_bound() for o in moving)
    _, T_r = reaction_times(scenario)
    out = {
        "moving_mode": scenario.scene.moving_mode,
        "human_speed_m_s": v_h,
        "human_peak_speed_m_s": max(o.peak_speed() for o in moving),
        # A declared speed bound below the motion's own peak: outside what is covered.
        "speed_bound_exceeded": any(o.speed_bound() < o.peak_speed() - 1e-9 for o in moving),
        "reaction_time_s": T_r,
    }
    if trigger_time is None or stop_time is None or len(t) < 3:
        return {"separation": out}
    k, rest = (int(np.searchsorted(t, x - 1e-9)) for x in (trigger_time, stop_time))
    speed = np.linalg.norm(np.gradient(ee, t, axis=0), axis=1)
    T_s = float(stop_time - trigger_time)
    terms = {
        "S_h_m": v_h * (T_r + T_s),
        "S_r_m": float(speed[k]) * T_r,
        "S_s_m": float(np.sum(np.linalg.norm(np.diff(ee[k : rest + 1], axis=0), axis=1))),
        "C_m": 0.0,
        "Z_d_m": 0.0,
        "Z_r_m": float(noise_margin),
    }
    out.update(
        braking_time_s=T_s,
        robot_speed_m_s=float(speed[k]),
        **terms,
        S_p_m=float(sum(terms.values())),
        distance_at_trigger_m=float(distance[k]),
        min_distance_after_trigger_m=float(np.min(distance[k:])),
    )
    return {"separation": out}


def format_separation(summary: dict) -> list[str]:
    """The printed summary's lines on the separation (none without moving obstacles)."""
    s = summary.get("separation")
    if not s:
        return []
    lines = [
        f"  moving obstacles ({s['moving_mode']}): speed bound {s['human_speed_m_s']:.2f} m/s "
        f"(peak {s['human_peak_speed_m_s']:.2f} m/s), reaction time {s['reaction_time_s']:.3f} s"
    ]
    if s.get("S_p_m") is not None:
        lines.append(
            "  ISO/TS 15066 at the trigger: S_p = S_h + S_r + S_s + C + Z_d + Z_r = "
            f"{s['S_h_m']:.3f} + {s['S_r_m']:.3f} + {s['S_s_m']:.3f} + {s['C_m']:g} + "
            f"{s['Z_d_m']:g} + {s['Z_r_m']:.3f} = {s['S_p_m']:.3f} m; kept: "
            f"{s['distance_at_trigger_m']:.3f} m at the trigger, "
            f"{s['min_distance_after_trigger_m']:.3f} m at least after"
        )
    return lines  # speed_bound_exceeded: a warning (drake_brake/warnings.py)
