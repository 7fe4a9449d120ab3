"""The stopping report: stopping time and distance of every braking law over ISO
10218-1 Annex B's grid of speed, payload and extension, against the time-optimal stop."""

from drake_brake.report.grid import DIRECTIONS, ReportParams, measured_extension
from drake_brake.report.optimum import OptimalStop, optimal_stop
from drake_brake.report.output import replay, replayed
from drake_brake.report.stops import report_rows
from drake_brake.report.write import pick_state_row, write_report

__all__ = [
    "DIRECTIONS",
    "OptimalStop",
    "ReportParams",
    "measured_extension",
    "optimal_stop",
    "pick_state_row",
    "replay",
    "replayed",
    "report_rows",
    "write_report",
]
