"""The campaign's runs, one JSON line each (runs.jsonl), appended and flushed as they finish.

A rerun with the same output folder skips the runs already there: a run is keyed by its
scenario index, its combination's label and a hash of the scenario and override texts (a
changed scenario or imperfection is a new run). A last line cut short by a kill is dropped
(the file is cut back to its last complete line) and that run is done again.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from drake_brake.errors import DrakeBrakeError

RUNS_FILE = "runs.jsonl"
# What a record's results are compared on; wall times differ from run to run.
WALL_TIME_FIELDS = ("wall_time_s", "task_wall_time_s")


def text_hash(scenario_text: str, override: str) -> str:
    """The run's identity: a hash of what it simulates."""
    digest = hashlib.sha256(f"{scenario_text}\n--- override\n{override}".encode())
    return digest.hexdigest()[:16]


def run_key(record: dict) -> tuple[int, str, str]:
    return (record["index"], record["combination"], record["text_hash"])


def without_wall_times(record: dict) -> dict:
    return {k: v for k, v in record.items() if k not in WALL_TIME_FIELDS}


class RunStore:
    """runs.jsonl in a campaign's output folder (created on the first append)."""

    def __init__(self, folder: Path, *, campaign: str):
        self.path = Path(folder) / RUNS_FILE
        self.campaign = campaign
        self._file = None

    def load(self) -> dict[tuple, dict]:
        """The finished runs by key. Raises DrakeBrakeError if the file holds another campaign's
        runs (another seed, template or generator setting): give another --out."""
        if not self.path.is_file():
            return {}
        data = self.path.read_bytes()
        complete = data[: data.rfind(b"\n") + 1]
        records = {}
        for number, line in enumerate(complete.decode("utf-8").splitlines(), 1):
            try:
                record = json.loads(line)
            except json.JSONDecodeError as e:
                raise DrakeBrakeError(f"{self.path}: line {number} is not JSON ({e})") from None
            if record.get("campaign") != self.campaign:
                raise DrakeBrakeError(
                    f"--out: {self.path} holds runs of campaign {record.get('campaign')}, not "
                    f"{self.campaign} (another seed, template or setting); give another --out"
                )
            records[run_key(record)] = record
        return records

    def repair(self) -> int:
        """Cuts a truncated last line off the file; returns the bytes removed."""
        if not self.path.is_file():
            return 0
        data = self.path.read_bytes()
        keep = data.rfind(b"\n") + 1
        if keep < len(data):
            with self.path.open("r+b") as f:
                f.truncate(keep)
        return len(data) - keep

    def append(self, record: dict) -> None:
        """Writes one run's line and flushes it (a kill loses at most the line being written)."""
        if self._file is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("a", encoding="utf-8")
        self._file.write(json.dumps({"campaign": self.campaign, **record}) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
