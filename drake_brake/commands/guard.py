"""`drake-brake guard`: the safety layer between a controller and an iiwa driver, over LCM.

    drake-brake guard --scenario NAME|FILE [--lcm-url URL] [--status-channel IIWA_STATUS]
                      [--nominal-channel IIWA_COMMAND_NOMINAL] [--command-channel IIWA_COMMAND]
                      [--status-timeout S] [--command-timeout S] [--no-driver-gravity]
                      [--duration S]
    drake-brake guard --scenario NAME|FILE --replay LOG [the channel flags]

Reads the driver's lcmt_iiwa_status and the user's torque commands (lcmt_iiwa_command), and
publishes the safe torque command every control period of the scenario, whose robot model,
scene and safety parameters it runs on (docs/guard.md). --replay runs a recorded LCM log
through the guard instead and prints where it would have braked.
"""

from __future__ import annotations

import ipaddress
import math
import re
import sys
from collections.abc import Sequence

from drake_brake.commands.common import ArgumentError, Parser, guarded, path_arg
from drake_brake.errors import DrakeBrakeError
from drake_brake.guard.params import (
    COMMAND_CHANNEL,
    NOMINAL_CHANNEL,
    STATUS_CHANNEL,
    GuardParams,
    validate_guard_params,
)
from drake_brake.scenario import load_scenario

PROVIDERS = ("udpm", "memq", "tcpq", "file")  # LCM's
REPORT_EVERY = 1.0  # s of guard time between checks of what changed (printed when it does)


def _parser() -> Parser:
    p = Parser(
        prog="drake-brake guard",
        description="The safety layer between a controller and an iiwa driver over LCM.",
    )
    p.add_argument(
        "--scenario",
        required=True,
        help="scenario YAML file, or a name in diagrams/ (the robot model, the scene, ε)",
    )
    p.add_argument("--scenario-text", default="", help="YAML merged on top of the scenario")
    p.add_argument("--lcm-url", default="", help="LCM URL (default: LCM's, $LCM_DEFAULT_URL)")
    p.add_argument("--status-channel", default=STATUS_CHANNEL, help="the driver's status")
    p.add_argument("--nominal-channel", default=NOMINAL_CHANNEL, help="the user's commands")
    p.add_argument("--command-channel", default=COMMAND_CHANNEL, help="the safe command")
    defaults = GuardParams()
    p.add_argument(
        "--status-timeout",
        type=float,
        default=defaults.status_timeout,
        help="s without a valid status before braking and falling silent "
        f"({defaults.status_timeout:g})",
    )
    p.add_argument(
        "--command-timeout",
        type=float,
        default=defaults.command_timeout,
        help=f"s without a valid user command before braking ({defaults.command_timeout:g})",
    )
    p.add_argument(
        "--no-driver-gravity",
        action="store_true",
        help="the torques on the channels are whole (the driver adds no gravity torque)",
    )
    p.add_argument("--duration", type=float, help="s to run (default: until Ctrl-C)")
    p.add_argument("--replay", help="an LCM log to run through the guard instead")
    return p


def _params(args) -> GuardParams:
    params = GuardParams(
        status_channel=args.status_channel,
        nominal_channel=args.nominal_channel,
        command_channel=args.command_channel,
        status_timeout=args.status_timeout,
        command_timeout=args.command_timeout,
        driver_gravity=not args.no_driver_gravity,
    )
    return params


def _check_params(params: GuardParams, control_period: float) -> GuardParams:
    """validate_guard_params, its messages naming the flag instead of the field."""
    try:
        return validate_guard_params(params, control_period)
    except DrakeBrakeError as e:
        field, _, rest = str(e).partition(":")
        raise ArgumentError(f"--{field.replace('_', '-')}:{rest}") from None


def check_lcm_url(url: str) -> str:
    """The URL, or ArgumentError: LCM itself only prints its complaint and goes on dead."""
    if url == "":
        return url
    match = re.fullmatch(r"([a-z]+)://([^?]*)(\?.*)?", url)
    if match is None or match.group(1) not in PROVIDERS:
        raise ArgumentError(
            f"--lcm-url: '{url}' is not an LCM URL; give PROVIDER://ADDRESS with PROVIDER one "
            f"of {', '.join(PROVIDERS)} (e.g. udpm://239.255.76.67:7667?ttl=0)"
        )
    if match.group(1) == "udpm":
        host, _, port = match.group(2).partition(":")
        try:
            ok = ipaddress.ip_address(host).is_multicast and (port == "" or 0 < int(port) < 65536)
        except ValueError:
            ok = False
        if not ok:
            raise ArgumentError(
                f"--lcm-url: '{url}' needs a multicast address and a port, e.g. "
                "udpm://239.255.76.67:7667?ttl=0"
            )
    return url


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    scenario = load_scenario(args.scenario, override=args.scenario_text)
    params = _check_params(_params(args), scenario.control_period)
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ArgumentError(f"--duration: must be a number of seconds > 0, got {args.duration}")
    if args.replay is not None:
        if args.lcm_url or args.duration is not None:
            flag = "--lcm-url" if args.lcm_url else "--duration"
            raise ArgumentError(f"{flag}: not used with --replay (the log is the input)")
        return _replay(path_arg(args.replay, "--replay"), scenario, params)
    return _run(check_lcm_url(args.lcm_url), scenario, params, args.duration)


def _replay(log, scenario, params) -> int:
    from drake_brake.guard.replay import check_log, format_replay, replay

    check_log(log)
    print(format_replay(replay(log, scenario, params), log))
    return 0


def _run(url: str, scenario, params: GuardParams, duration: float | None) -> int:
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    from drake_brake.guard import Guard

    lcm = DrakeLcm(url) if url else DrakeLcm()
    guard = Guard(scenario=scenario, lcm=lcm, params=params)
    guard.warm_up()
    simulator = Simulator(guard)
    simulator.set_target_realtime_rate(1.0)
    simulator.Initialize()
    context = simulator.get_context()
    print(
        f"guard on {lcm.get_lcm_url()}: reading {params.status_channel} and "
        f"{params.nominal_channel}, publishing {params.command_channel} every "
        f"{1e3 * scenario.control_period:g} ms once both have arrived "
        f"({'until Ctrl-C' if duration is None else f'for {duration:g} s'})",
        flush=True,
    )
    seen = {"publish": 0.0, "braking": 0.0}
    end = math.inf if duration is None else duration
    try:
        while context.get_time() < end:
            simulator.AdvanceTo(min(end, context.get_time() + REPORT_EVERY))
            _report_changes(guard, simulator, seen)
    finally:
        print(_summary(guard, simulator), flush=True)
    return 0


def _report_changes(guard, simulator, seen: dict) -> None:
    context = guard.GetMyContextFromRoot(simulator.get_context())
    t = simulator.get_context().get_time()
    for port, on, off in (
        ("publish", "publishing", "silent (no valid status: the driver holds the arm)"),
        ("braking", "braking", None),
    ):
        value = float(guard.GetOutputPort(port).Eval(context)[0])
        if value != seen[port]:
            text = on if value > 0.5 else off
            if text:
                print(f"t = {t:.1f} s: {text}", flush=True)
            seen[port] = value


def _summary(guard, simulator) -> str:
    context = guard.GetMyContextFromRoot(simulator.get_context())
    t = simulator.get_context().get_time()
    braking = guard.GetOutputPort("braking").Eval(context)[0] > 0.5
    fired = guard.GetOutputPort("fired").Eval(context)[0] > 0.5
    fault = guard.fault_text(simulator.get_context())
    parts = [f"guard ran {t:.3f} s at {simulator.get_actual_realtime_rate():.2f}× real time"]
    if fired:
        trigger = guard.layer.trigger
        time_fired = trigger.GetOutputPort("time_fired").Eval(
            trigger.GetMyContextFromRoot(simulator.get_context())
        )[0]
        parts.append(f"the trigger fired at t = {time_fired:.4f} s")
    if fault:
        parts.append(f"fault {fault}")
    if not braking:
        parts.append("did not brake")
    return "; ".join(parts)


if __name__ == "__main__":
    sys.exit(guarded(main)(None))
