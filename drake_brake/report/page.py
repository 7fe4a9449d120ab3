"""The report page (Markdown, beside its PNG curves and data)."""

from __future__ import annotations

from drake_brake.report.grid import ReportParams
from drake_brake.report.output import FILES, TABLE_HEAD, ratio_summary, table_line

DEFINITIONS = """\
- **Stop**: the braking law's torque, held every control tick (zero-order hold) on the continuous
  plant (`BrakingSimulator`, error-controlled), until every |q̇_i| ≤ 0.01 rad/s. A rest reached
  only after a joint ran past its position limit counts as no stop (the arm fell and swung).
- **Reaction** (time t_r = latency + one trigger tick): the arm goes on at its initial speed;
  joint i travels |q̇_i|·t_r, the flange |v_flange|·t_r. **Braking**: from the state to rest.
  **Stopping** = reaction + braking. Flange distances are path lengths (1 ms samples).
- **Speed** s: every joint at s·q̇_max, each towards the far side of its range (+ from the
  middle), except the shoulder (joint 2), which moves with gravity (outward, falling: the harder
  stop) or against it.
- **Extension** e: the flange's horizontal distance from joint 1's axis over the arm's reach. The
  stretched arm is the longest its limits allow (the flange farthest from the shoulder; q = 0 for
  an arm straight at 0); tilting its shoulder from upright (the flange nearest the axis) outward,
  the reach is the largest distance, and the state of e is the shoulder angle where the distance
  is e·reach, every other joint as stretched.
- **Torque**: the laws' torque stays within ±limit_scale·τ_max, except on a joint whose weight
  that cannot hold: there up to τ_max (`BrakingLaw.torque_limit`). **Cannot hold**: at its rest
  pose gravity needs more than that (τ_max); the stop is real, but the holding brakes must take
  over at once (as in a category-1 stop).
- **Payload** p: p × the rated payload, 5 cm past the flange; the law knows it exactly.
- **TOPP-RA**: the torque-limited time-optimal stop along the initial joint-space direction
  (Drake's `Toppra`, shortest feasible path by bisection), to the same rest criterion, in the
  laws' torque box at the initial pose widened by each joint's viscous damping at the initial
  speed (a lower bound for stops along that direction). **ratio** = braking time / TOPP-RA time.
  "—": no stop exists along the path within the torque box (gravity alone needs more). It
  minimises time, not distance: a law on another path (joint damping) can stop the flange in
  less distance and more time, and, where its path reaches poses whose weight takes τ_max that
  the straight path does not, in less time too (ratio < 1). It does not check the position
  limits.
"""


def page(rows: list[dict], params: ReportParams, pngs: dict[str, str], command: str) -> str:
    lines = [
        "# Stopping report (ISO 10218-1 Annex B style)",
        "",
        f"Robot `{params.model}`; rated payload {params.rated_payload:g} kg; braking torque "
        f"≤ {params.limit_scale:g}·τ_max (τ_max on a joint whose weight that cannot hold); "
        f"latency {1e3 * params.latency:g} ms, control period "
        f"{1e3 * params.control_period:g} ms (reaction time {1e3 * params.reaction_time:g} ms); "
        f"smoothing `{params.smoothing}`. Made by `{command}`.",
        "",
        "## Definitions",
        "",
        DEFINITIONS,
        "## Each law against the time-optimal stop",
        "",
        *ratio_summary(rows, params.laws),
        "",
    ]
    for direction, png in pngs.items():
        lines += [f"## Shoulder moving {direction.replace('_', ' ')}", "", f"![curves]({png})", ""]
        lines += [TABLE_HEAD] + [table_line(r) for r in rows if r["direction"] == direction]
        lines += [""]
    lines += [
        "## Reproducing a stop",
        "",
        f"`{FILES['state']}` holds one reported stop's state, law and payload, and what it gave;",
        f"`drake-brake report --replay {FILES['state']}` (or `drake_brake.report.replay(path)`)",
        "brakes again from it with `BrakingSimulator` and prints then and now",
        f"(tests/test_report.py checks 1 ms and 1 mm). Data: `{FILES['json']}`, `{FILES['csv']}`.",
        "",
    ]
    return "\n".join(lines)
