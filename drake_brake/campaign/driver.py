"""A campaign from start to end: generate the scenarios, confirm each collides unguarded, run
the guarded grid on the confirmed ones, every run appended to the store as it finishes; runs
already in the store are not run again."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections import Counter

from drake_brake.campaign.execute import Task
from drake_brake.campaign.generate import Generated, GeneratorParams
from drake_brake.campaign.grid import Combination
from drake_brake.campaign.progress import ProgressBar
from drake_brake.campaign.store import RunStore, run_key, text_hash
from drake_brake.campaign.tasks import generate_task, run_task

NOT_CONFIRMED = "unguarded simulation does not collide"
UNGUARDED_FAILED = "unguarded simulation raised"


@dataclasses.dataclass(kw_only=True)
class CampaignSpec:
    """What a campaign runs: n scenarios from the template (its YAML text) and generator
    parameters, over the guarded combinations."""

    template_text: str
    n: int  # ≥ 1, scenarios
    params: GeneratorParams
    combinations: list[Combination]

    def campaign_id(self) -> str:
        """Names the scenarios (template, generator settings and seed), not n nor the grid: a
        rerun with more scenarios or combinations extends the same campaign."""
        settings = json.dumps(dataclasses.asdict(self.params), sort_keys=True)
        return hashlib.sha256(f"{self.template_text}\n{settings}".encode()).hexdigest()[:12]


@dataclasses.dataclass(kw_only=True)
class CampaignResult:
    generated: dict[int, Generated]  # by index
    confirmed: list[int]  # indices whose unguarded run collided
    records: list[dict]  # every run's record, this invocation's and resumed ones
    resumed: int  # runs found in the store, not run again
    not_confirmed: dict[int, str]  # index: why it was left out after its unguarded run

    def drawn_dropped(self) -> tuple[int, Counter]:
        """Candidates drawn, and dropped by reason (the kinematic checks, then the unguarded
        confirmation)."""
        dropped = Counter()
        for g in self.generated.values():
            dropped.update(g.dropped)
        dropped.update(self.not_confirmed.values())
        return sum(g.drawn for g in self.generated.values()), dropped


class _Session:
    """The handler of one campaign's results (see execute.Handler)."""

    def __init__(self, spec: CampaignSpec, store: RunStore, bar: ProgressBar | None):
        self.spec, self.store, self.bar = spec, store, bar
        self.done = store.load()
        self.result = CampaignResult(
            generated={}, confirmed=[], records=[], resumed=0, not_confirmed={}
        )
        self.total = spec.n * (1 + len(spec.combinations))
        self.counts = Counter()

    def generate_tasks(self) -> list[Task]:
        args = (self.spec.template_text,)
        return [
            Task(fn=generate_task, args=(*args, i, self.spec.params), tag=("generate", i))
            for i in range(self.spec.n)
        ]

    def handle(self, task: Task, result) -> list[Task]:
        if task.tag[0] == "generate":
            return self._generated(task.tag[1], result)
        index, combination = task.tag[1], task.tag[2]
        self._record(index, combination, task.args, result)
        return self._after(index, combination)

    def _generated(self, index: int, g) -> list[Task]:
        if not isinstance(g, Generated):  # the task itself failed (execute.failed)
            g = Generated(index=index, text=None, drawn=1, dropped={g["error"]: 1})
        self.result.generated[g.index] = g
        if g.text is None:
            self.total -= 1 + len(self.spec.combinations)
            self._show()
            return []
        return self._runs(g.index, [Combination(guarded=False)])

    def _runs(self, index: int, combinations: list[Combination]) -> list[Task]:
        """Tasks for the combinations' runs of scenario index; those already in the store are
        handled at once."""
        text, tasks = self.result.generated[index].text, []
        for c in combinations:
            key = (index, c.label, text_hash(text, c.override()))
            if key in self.done:
                self.result.resumed += 1
                self._count(self.done[key])
                tasks += self._after(index, c)
            else:
                tasks.append(Task(fn=run_task, args=(text, c.override()), tag=("run", index, c)))
        return tasks

    def _record(self, index: int, c: Combination, args: tuple, result: dict) -> None:
        record = {
            "index": index,
            "combination": c.label,
            "text_hash": text_hash(*args),
            "guarded": c.guarded,
            "controller": c.controller or None,
            "smoothing": c.smoothing or None,
            "predictor": c.predictor or None,
            "imperfection": c.imperfection if c.guarded else None,
            **result,
        }
        self.store.append(record)
        self.done[run_key({**record, "campaign": self.store.campaign})] = record
        self._count(record)

    def _after(self, index: int, c: Combination) -> list[Task]:
        """After scenario index's run of c: if it was the unguarded confirmation, the guarded
        grid (when it collided) or nothing (the scenario is left out)."""
        if c.guarded:
            return []
        text = self.result.generated[index].text
        record = self.done[(index, c.label, text_hash(text, c.override()))]
        if record.get("error") or not record.get("collided"):
            reason = UNGUARDED_FAILED if record.get("error") else NOT_CONFIRMED
            self.result.not_confirmed[index] = reason
            self.total -= len(self.spec.combinations)
            self._show()
            return []
        self.result.confirmed.append(index)
        return self._runs(index, self.spec.combinations)

    def _count(self, record: dict) -> None:
        self.result.records.append(record)
        self.counts["done"] += 1
        if record.get("guarded"):
            self.counts["collisions"] += bool(record.get("collided"))
        self.counts["errors"] += bool(record.get("error"))
        self._show()

    def _show(self, final: bool = False) -> None:
        if self.bar is not None:
            self.bar.update(
                final=final,
                done=self.counts["done"],
                total=self.total,
                resumed=self.result.resumed,
                collisions=self.counts["collisions"],
                errors=self.counts["errors"],
            )


def run_campaign(
    spec: CampaignSpec, store: RunStore, backend, *, bar: ProgressBar | None = None
) -> CampaignResult:
    """Runs the campaign on backend (execute.SerialBackend or DaskBackend), appending each new
    run to store; returns every scenario and record."""
    store.repair()
    session = _Session(spec, store, bar)
    try:
        backend.run(session.generate_tasks(), session.handle)
    finally:
        store.close()
    session._show(final=True)
    session.result.confirmed.sort()
    return session.result
