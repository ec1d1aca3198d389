"""Chapter 4 regenerated on evaluation worlds (§4.4): Table 4.2 (four drives, fixed against online CQP), Table 4.3
(drive_0093 per class), Figures 4.2 (per-frame accuracy with and without reference labels), 4.6 (relative
accuracy), 4.8 (Θ across the drive_0093 → drive_0071 switch), 4.9 (online, partial online and fixed after the
switch) and 4.10 (sensitivity to B), each under every loss named with the hindsight oracle beside, the
thesis's numbers beside ours; and the leaderboard of every learner on the switch scenarios.

Fixed CQP is the learner `frozen`, online CQP `adagrad-reset` (Algorithm 6), partial online CQP
`partial:inner=adagrad-reset`, each with the ADAGRAD-with-reset spec tuned under the loss (`role_learners`); the
leaderboard runs every learner with the spec `cqp-env tune-learners` chose for it under each loss (the same
budget for all, cqp_env/runs/learners.yaml), or with its defaults where none was tuned. Run seed k is evaluation
world 3000 + 10·k + i of segment i. Everything runs as one resumable sweep under DIR/chapter4/.runs/ (the runner
keys and keeps finished runs), then the oracles.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from cqp_env.core.metrics import interval_label
from cqp_env.oracle import OracleBudget
from cqp_env.reproduce.chapter4 import items
from cqp_env.reproduce.chapter4.runs import Runs, cut_scenario, env_options, read_oracles, read_runs
from cqp_env.reproduce.files import json_safe, write_item
from cqp_env.reproduce.chapter4.thesis import FIGURES
from cqp_env.scenarios import SHIPPED_DIR, Scenario, range_world_seed
from cqp_env.core.storage import write_text_atomic
import learners
from cqp_env.crf.loss_file import TUNED_PATH
from cqp_env.crf.loss_file import resolve_loss
from cqp_env.reproduce.chapter4 import figures
from cqp_env.reproduce.chapter4 import tables
from cqp_env.reproduce.chapter4.leaderboard import leaderboard, leaderboard_markdown
from cqp_env.reproduce.chapter4.runs import fit_oracles
from cqp_env.reproduce.chapter4.tables import figure_summary_markdown
from cqp_env.runs.learner_specs import LEARNERS_PATH, tuned_specs
from cqp_env.runs.plot_style import curves_label
from cqp_env.runs.runner import sweep

DRIVES = ("drive_0071", "drive_0095", "drive_0038", "drive_0093")
LEARNERS = {"fixed": "frozen", "online": "adagrad-reset", "partial": "partial:inner=adagrad-reset"}
FULL_RECOVERY = 50  # Figure 4.9: the first 50 frames after the switch
LEADERBOARD = ("drive_0093_to_0071.yaml", "dusk_ladder_025.yaml", "dusk_ladder_050.yaml", "dusk_ladder_075.yaml",
               "dusk_ladder_100.yaml", "gradual_drift.yaml")


@dataclass(frozen=True)
class Chapter4Config:
    """What Chapter 4 is computed on: worlds, losses, scenarios and their lengths, B values, the oracle's budget."""

    run_seeds: tuple = (0, 1, 2, 3, 4)
    losses: tuple = ("thesis", "tuned")
    drives: tuple = tuple((d.split("_")[1], f"{d}.yaml") for d in DRIVES)  # Table 4.2: (drive id, scenario)
    class_drive: str = "0093"            # Table 4.3 and Figure 4.2
    drive_frames: int | None = None      # frames per drive (None: the scenario's 300)
    switch: str = "drive_0093_to_0071.yaml"
    switch_frames: int | None = None     # frames per segment of every switch scenario (None: their own)
    recovery_frames: int = FULL_RECOVERY  # Figure 4.9's window after the switch
    b_drive: str = "0038"                # Figure 4.10
    b_values: tuple = (1, 5, 10, 20)
    leaderboard: tuple = LEADERBOARD
    leaderboard_learners: tuple | None = None  # None: every learner in learners.available()
    final_frames: int = 10               # the leaderboard's final accuracy: mean over the stream's last frames
    oracle_budget: OracleBudget = field(default_factory=OracleBudget)
    specs_file: str | None = None        # the learners' tuned specs (None: cqp_env/runs/learners.yaml)

    def with_run_seeds(self, seeds) -> "Chapter4Config":
        """The same configuration on other evaluation worlds."""
        return dataclasses.replace(self, run_seeds=tuple(int(s) for s in seeds))

    def with_frames(self, frames: int) -> "Chapter4Config":
        """Every segment cut to `frames` frames, Figure 4.9's window (and recovery) at most that."""
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 2:
            raise ValueError(f"chapter 4: frames must be an integer ≥ 2, got {frames!r}")
        return dataclasses.replace(self, drive_frames=frames, switch_frames=frames,
                                   recovery_frames=min(FULL_RECOVERY, frames))


FULL = Chapter4Config()
QUICK = Chapter4Config(run_seeds=(0, 1), drive_frames=4, switch_frames=4, recovery_frames=4, b_values=(1, 10),
                       leaderboard=("drive_0093_to_0071.yaml", "dusk_ladder_100.yaml", "gradual_drift.yaml"),
                       final_frames=2, oracle_budget=OracleBudget(fit_frames=4, batch=2, steps=30, checkpoints=3,
                                                                  restarts=0))


def available_losses(losses) -> tuple:
    """The configured losses that exist now (`tuned` needs its loss file), and a note on any left out."""
    kept = tuple(loss for loss in losses if loss != "tuned" or TUNED_PATH.exists())
    if not kept:
        raise ValueError(f"chapter 4: none of the losses {list(losses)} exists")
    left = [loss for loss in losses if loss not in kept]
    return kept, (f"The loss {', '.join(left)} is not reported: its loss file ({TUNED_PATH}) does not exist yet "
                  "(`cqp-env tune-loss` writes it)." if left else "")


def board_specs(loss: str, config: Chapter4Config) -> dict:
    """{learner: spec} the leaderboard runs under `loss`: the tuned spec where `cqp-env tune-learners` chose one
    under this loss, else the learner's name (its defaults)."""
    tuned = tuned_specs(loss, config.specs_file or LEARNERS_PATH)
    return {name: tuned.get(name, name) for name in config.leaderboard_learners or learners.available()}


def specs_sentence(specs: dict) -> str:
    """Which hyperparameters the leaderboard's learners ran with under each loss."""
    words = []
    for loss, by_learner in specs.items():
        tuned = [spec for name, spec in by_learner.items() if spec != name]
        words.append(f"Under the {loss} loss, " + (
            f"the learners ran with the specs `cqp-env tune-learners` chose with one budget for all: "
            f"{', '.join(f'`{t}`' for t in tuned)}; any other with its defaults." if tuned else
            "every learner ran with its default hyperparameters (none was tuned under it)."))
    return " ".join(words)


def role_learners(loss: str, specs: dict | None = None) -> dict:
    """Fixed, online and partial CQP's learner specs under `loss`: ADAGRAD-with-reset's tuned spec among `specs`
    (the leaderboard's), else the one named in the loss file's provenance (`cqp-env tune-loss`), else its defaults;
    partial CQP runs the same rule on its partial updates."""
    tuned = (specs or {}).get(LEARNERS["online"])
    if tuned in (None, LEARNERS["online"]):
        tuned = resolve_loss(loss).provenance.get("learner")
    name, _, hyper = tuned.partition(":") if isinstance(tuned, str) else ("", "", "")
    if name != LEARNERS["online"]:
        return dict(LEARNERS)
    return {"fixed": LEARNERS["fixed"], "online": tuned, "partial": LEARNERS["partial"] + ("," + hyper if hyper else "")}


def _path(name) -> str:
    path = Path(name)
    return str(path if path.is_absolute() else SHIPPED_DIR / path)


@dataclass
class Plan:
    """The cut scenarios and every group of runs the items read."""

    drives: dict            # drive id -> cut Scenario
    board: dict             # scenario name -> cut Scenario (the switch scenario among them)
    switch: Scenario
    runs: dict              # key -> Runs
    specs: dict             # loss -> {learner: spec} the leaderboard runs (board_specs)
    roles: dict             # loss -> {role: spec} of fixed, online and partial CQP (role_learners)

    def tasks(self, out) -> list:
        """Every run once (groups share runs, e.g. the switch in Figure 4.9 and the leaderboard)."""
        tasks = {}
        for runs in self.runs.values():
            for task in runs.tasks(out):
                tasks.setdefault(task.stem, task)
        return list(tasks.values())


def plan(config: Chapter4Config, losses, out) -> Plan:
    """Cut every scenario under `out`/.scenarios/ and name the runs of every item."""
    folder = Path(out) / ".scenarios"
    seeds = tuple(config.run_seeds)
    drives = {d: cut_scenario(_path(p), folder, config.drive_frames) for d, p in config.drives}
    cut = {name: cut_scenario(_path(name), folder, config.switch_frames, config.recovery_frames)
           for name in dict.fromkeys((config.switch, *config.leaderboard))}
    board = {scenario.name: scenario for scenario in cut.values()}
    switch = cut[config.switch]
    runs, all_specs, all_roles = {}, {}, {}
    for loss in losses:
        specs = all_specs[loss] = board_specs(loss, config)
        roles = all_roles[loss] = role_learners(loss, specs)
        for d, path in drives.items():
            for role in ("fixed", "online"):
                runs[("drive", d, role, loss)] = Runs(path, roles[role], env_options(loss), seeds)
        for role in roles:
            runs[("switch", role, loss)] = Runs(switch, roles[role], env_options(loss), seeds)
        b_scenario = drives[config.b_drive]
        own_b = b_scenario.env.B
        for b in config.b_values:
            extra = {} if int(b) == own_b else {"B": int(b)}
            runs[("B", int(b), loss)] = Runs(b_scenario, roles["online"], env_options(loss, **extra), seeds)
        for name, path in board.items():
            for learner, spec in specs.items():
                runs[("board", name, learner, loss)] = Runs(path, spec, env_options(loss), seeds)
    return Plan(drives, board, switch, runs, all_specs, all_roles)


def run_all(plan_: Plan, config: Chapter4Config, out, backend: str = "local", workers: int = 2, progress=True,
            address: str | None = None):
    """Sweep every run (resumable; each world's frames prepared once, by the backend's workers), then fit the
    missing oracles."""
    tasks = plan_.tasks(out)
    sweep(tasks, backend=backend, workers=workers, address=address, progress=progress)
    fit_oracles([*plan_.drives.values(), *plan_.board.values()], config.run_seeds, out, config.oracle_budget,
                backend=backend, workers=workers, address=address, progress=progress)


def reproduce(out, config: Chapter4Config = FULL, backend: str = "local", workers: int = 2, progress=True,
              board_out=None, address: str | None = None) -> str:
    """Run and write everything of Chapter 4 under `out` and the leaderboard beside it (`board_out`, default the
    folder above `out`); return the Markdown of every item."""
    out = Path(out)
    runs_dir = out / ".runs"
    losses, note = available_losses(config.losses)
    plan_ = plan(config, losses, runs_dir)
    run_all(plan_, config, runs_dir, backend, workers, progress, address)
    seeds = list(config.run_seeds)

    def get(key):
        return read_runs(plan_.runs[key], runs_dir)

    def oracles(scenario):
        return read_oracles(scenario, seeds, runs_dir)

    provenance = {"seeds": seeds, "loss_names": list(losses), "note": note,
                  "learners": plan_.roles, "leaderboard_specs": plan_.specs,
                  "config": json_safe(dataclasses.asdict(config)),
                  "interval": "Student-t 95 % over run seeds (one evaluation world each); differences paired by world"}

    def about(spec, extra="", thesis=True):
        worlds = {s.name: [range_world_seed("evaluation", k, i) for k in seeds] for i, s in enumerate(spec.segments)}
        frames = {s.name: s.frames for s in spec.segments}
        return (f"Scenario {spec.name} ({frames} frames), evaluation worlds {worlds} (run seeds {seeds}), B = "
                f"{spec.env.B}{extra}; {interval_label(len(seeds))} worlds"
                + ("; thesis (KITTI) in brackets." if thesis else "."))

    over = f"{curves_label(len(seeds), 'worlds')}, run seeds {seeds}"  # what every figure's curves are
    drive_runs = {d: {loss: {r: get(("drive", d, r, loss)) for r in ("fixed", "online")} for loss in losses}
                  for d in plan_.drives}
    drive_oracles = {d: oracles(p) for d, p in plan_.drives.items()}
    sections = []

    table = items.table_4_2(drive_runs, drive_oracles, losses)
    text = tables.table_4_2_markdown(table, "\n".join(f"- {about(p)}" for p in plan_.drives.values()))
    write_item(out, "table_4_2", {**table, **provenance}, "## Table 4.2\n\n" + text)
    sections.append("## Table 4.2\n\n" + text)

    c = config.class_drive
    if c in drive_runs:
        table = items.table_4_3(drive_runs[c])
        text = tables.table_4_3_markdown(table, about(plan_.drives[c]) + " The oracle file holds no per-class scores.")
        write_item(out, "table_4_3", {**table, **provenance, "drive": c}, "## Table 4.3\n\n" + text)
        sections.append("## Table 4.3\n\n" + text)

        data = items.figure_4_2(drive_runs[c], drive_oracles[c])
        figures.figure_4_2(data, out / "figure_4_2.png", f"drive_{c}: per-frame accuracy, {over}")
        sections.append(_figure(out, "figure_4_2", "Figure 4.2", data, provenance, about(plan_.drives[c])))

    data = items.figure_4_6(drive_runs, losses)
    figures.figure_4_6(data, out / "figure_4_6.png", f"Online − fixed accuracy per frame (paired by world), {over}")
    sections.append(_figure(out, "figure_4_6", "Figure 4.6", data, provenance,
                            "\n".join(f"- {about(p)}" for p in plan_.drives.values())))

    switch_spec = plan_.switch
    switch, window = switch_spec.switch_frames()[0], switch_spec.recovery_frames
    switch_runs = {loss: {r: get(("switch", r, loss)) for r in LEARNERS} for loss in losses}
    data = items.figure_4_8({loss: by["online"] for loss, by in switch_runs.items()}, switch, window)
    figures.figure_4_8(data, out / "figure_4_8.png", f"{switch_spec.name}: online CQP's Θ, {over}")
    sections.append(_figure(out, "figure_4_8", "Figure 4.8", data, provenance, about(plan_.switch)))

    data = items.figure_4_9(switch_runs, oracles(plan_.switch), switch, window)
    figures.figure_4_9(data, out / "figure_4_9.png", f"{switch_spec.name}: the {window} frames after the switch, {over}")
    sections.append(_figure(out, "figure_4_9", "Figure 4.9", data, provenance, about(plan_.switch),
                            tables.figure_4_9_markdown(data)))

    b = config.b_drive
    data = items.figure_4_10({loss: {v: get(("B", int(v), loss)) for v in config.b_values} for loss in losses},
                             {loss: drive_runs[b][loss]["fixed"] for loss in losses}, drive_oracles[b])
    figures.figure_4_10(data, out / "figure_4_10.png", f"drive_{b}: online CQP against B, {over}")
    sections.append(_figure(out, "figure_4_10", "Figure 4.10", data, provenance,
                            about(plan_.drives[b], f" (the figure varies B over {list(config.b_values)})"),
                            tables.figure_4_10_markdown(data)))
    markdown = "\n\n".join(sections)
    write_text_atomic(out / "README.md", "# Chapter 4 regenerated\n\n" + (note + "\n\n" if note else "") + markdown + "\n")

    specs = plan_.specs
    board = leaderboard({n: {loss: {learner: get(("board", n, learner, loss)) for learner in specs[loss]}
                             for loss in losses} for n in plan_.board},
                        {n: oracles(p) for n, p in plan_.board.items()}, config.final_frames)
    board_out = Path(board_out) if board_out is not None else out.parent
    text = leaderboard_markdown(board, "\n".join(f"- {about(p, thesis=False)}" for p in plan_.board.values())
        + f"\n\nFinal accuracy: mean over the last {config.final_frames} frames; "
        "regret: Σ over frames of (oracle − learner accuracy). " + specs_sentence(specs) + " " + note)
    write_item(board_out, "leaderboard", {"scenarios": board, **provenance}, "# Leaderboard\n\n" + text)
    return markdown + "\n\n## Leaderboard\n\n" + text


def _figure(out: Path, name: str, title: str, data: dict, provenance: dict, about: str, table: str = "") -> str:
    """Write a figure's data and Markdown (what ran, the thesis's statement, ours, the image, a table); return it."""
    text = figure_summary_markdown(title, about, FIGURES[name], data["agreement"], f"{name}.png")
    text += "\n\n" + table if table else ""
    write_item(out, name, {**data, **provenance}, text)
    return text
