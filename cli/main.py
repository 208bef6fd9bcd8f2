"""vic-run: the command line of vic."""

from __future__ import annotations

import sys

import click

import vic


def fail(message: str, code: int = 2):
    """Print an error (no traceback) and exit with `code`."""
    click.echo(f"Error: {message}", err=True)
    sys.exit(code)


def _read_log(path: str):
    from vic.logs.reader import LogError, read

    try:
        return read(path)
    except LogError as exc:
        fail(str(exc))


class _Group(click.Group):
    """Files that cannot be read or written end any command with a message, not a traceback."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except OSError as exc:
            raise click.ClickException(f"{exc.filename or ''}: {exc.strerror or exc}") from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(vic.__version__, prog_name="vic-run")
def main() -> None:
    """Learn variable impedance from demonstration and test it in co-simulation."""


@main.command()
@click.option("-o", "--out", type=click.Path(file_okay=False), default=None,
              help="Folder to write into (default: fmu_src/generated of this checkout).")
@click.option("--check", is_flag=True, help="Only check that the folder is up to date.")
def codegen(out: str | None, check: bool) -> None:
    """Generate the WAM's kinematics, Jacobian, g(q) and H(Q) as C with CasADi."""
    from vic.model import codegen as gen

    folder = gen.DEFAULT_OUT if out is None else out
    if check:
        stale = gen.stale_files(folder)
        if stale:
            raise click.ClickException(
                f"{folder}: out of date: {', '.join(stale)}; run `vic-run codegen`")
        click.echo(f"{folder}: up to date")
        return
    for path in gen.write(folder):
        click.echo(f"wrote {path}")


@main.group()
def demos() -> None:
    """Demonstrations of the give-water task."""


@demos.command("generate")
@click.option("-o", "--out", type=click.Path(file_okay=False), required=True,
              help="Folder to write the demonstration CSV files into.")
@click.option("-n", "--count", type=click.IntRange(min=2), default=20, show_default=True)
@click.option("--seed", type=int, default=0, show_default=True)
def demos_generate(out: str, count: int, seed: int) -> None:
    """Write a seeded set of synthetic give-water demonstrations."""
    from vic.demos.give_water import write_set

    paths = write_set(out, count, seed)
    click.echo(f"wrote {len(paths)} demonstrations to {out}")


@demos.command("from-log")
@click.argument("log_file", type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="Demonstration CSV file to write.")
@click.option("--every", type=click.IntRange(min=1), default=20, show_default=True,
              help="Keep every N-th control step (20: 50 Hz at 1 kHz).")
def demos_from_log(log_file: str, out: str, every: int) -> None:
    """Save the TCP trajectory of a logged run as a demonstration."""
    import numpy as np

    from vic.demos.trajectory import Trajectory, load, save

    log = _read_log(log_file)
    if len(log.t) < 10 * every:
        fail(f"{log_file}: {len(log.t)} steps logged, too few for a demonstration")
    keep = slice(0, None, every)
    quat = log.ee_quat[keep] / np.linalg.norm(log.ee_quat[keep], axis=1, keepdims=True)
    save(Trajectory(log.t[keep] - log.t[0], log.ee_pos[keep], quat), out)
    load(out)  # what we wrote passes the loader's checks
    click.echo(f"wrote {out} ({len(quat)} samples)")


def _demonstrations(source: str):
    """Trajectories from a demonstration folder, or from the demonstrations of a scenario."""
    from vic.demos.trajectory import DemoError, load_folder
    from vic.scenario import ScenarioError, load

    try:
        if source.endswith(".toml"):
            scenario = load(source)
            if scenario.demonstrations is None:
                fail(f"{source}: the scenario names a schedule ({scenario.schedule}), "
                     "not demonstrations to fit")
            return load_folder(scenario.demonstrations)
        return load_folder(source)
    except (DemoError, ScenarioError) as exc:
        fail(str(exc), 2 if isinstance(exc, ScenarioError) else 1)


@main.command()
@click.argument("source", type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="Schedule file to write.")
@click.option("--period", type=click.FloatRange(min=0, min_open=True), default=0.1,
              show_default=True, help="Sample time of the schedule, s.")
@click.option("--r", "latent", type=click.IntRange(1, 6), default=None,
              help="Latent dimension (default: the 95 % singular-value rule).")
@click.option("--keep", type=click.FloatRange(0, 1, min_open=True), default=0.95,
              show_default=True, help="Information the rule keeps.")
@click.option("--scalar-samples", type=click.IntRange(min=0), default=0, show_default=True,
              help="Samples for the quaternion scalar part's covariance (0: linearised).")
def fit(source: str, out: str, period: float, latent: int | None, keep: float,
        scalar_samples: int) -> None:
    """Fit ProMP, DR-ProMP and the stiffness schedule to demonstrations.

    SOURCE is a folder of demonstration files or a scenario file (its demonstrations).
    """
    from vic.learning.fit import FitOptions, fit_schedule
    from vic.learning.schedule import save

    trajectories = _demonstrations(source)
    options = FitOptions(period=period, r=latent, keep=keep, scalar_samples=scalar_samples)
    schedule = fit_schedule(trajectories, options)
    save(schedule, out)
    ratio = schedule.meta["information_ratio"][schedule.r - 1]
    click.echo(f"fitted {len(trajectories)} demonstrations: r = {schedule.r} "
               f"({100 * ratio:.1f} % of the singular values), {len(schedule.t)} samples "
               f"every {period} s; wrote {out}")


@main.command()
@click.argument("source", type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="FMU file to write.")
@click.option("--fmi", type=click.Choice(["3", "2"]), default="3", show_default=True,
              help="FMI version.")
def export(source: str, out: str, fmi: str) -> None:
    """Build the controller FMU with a schedule inside (resources/schedule.vics).

    SOURCE is a schedule file or a scenario file (its schedule, fitted if it names
    demonstrations).
    """
    import tempfile
    from pathlib import Path

    from vic.controller.export import ExportError
    from vic.controller.export import export as build
    from vic.demos.trajectory import DemoError
    from vic.learning.schedule import ScheduleError, load
    from vic.scenario import ScenarioError
    from vic.scenario import load as load_scenario

    try:
        with tempfile.TemporaryDirectory() as tmp:
            schedule_file = source
            if source.endswith(".toml"):
                from vic.cosim.runner import prepare_schedule
                schedule_file = prepare_schedule(load_scenario(source), Path(tmp) / "s.vics")
            load(schedule_file)
            path = build(schedule_file, out, int(fmi))
    except ScenarioError as exc:
        fail(str(exc))
    except (ScheduleError, ExportError, DemoError) as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"wrote {path} (FMI {fmi}.0 co-simulation)")


@main.command("plot-stiffness")
@click.argument("schedule_file", type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="PNG file to write.")
def plot_stiffness(schedule_file: str, out: str) -> None:
    """Plot the column norms of K_P over time, as the paper's Fig. 5."""
    from vic.learning.schedule import ScheduleError, load
    from vic.plots import stiffness_norms

    try:
        schedule = load(schedule_file)
    except ScheduleError as exc:
        raise click.ClickException(str(exc)) from None
    stiffness_norms(schedule, out)
    click.echo(f"wrote {out}")


@main.command()
@click.argument("scenario_file", type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), default=None,
              help="MCAP log to write (default: the scenario's output).")
@click.option("--fmi", type=click.Choice(["3", "2"]), default="3", show_default=True,
              help="FMI version of the controller FMU.")
@click.option("--gui", is_flag=True, help="Show PyBullet's window.")
def run(scenario_file: str, out: str | None, fmi: str, gui: bool) -> None:
    """Run a scenario: the controller FMU and the PyBullet WAM, logged to MCAP."""
    from vic.controller.export import ExportError
    from vic.cosim.fmu import ControllerError
    from vic.cosim.runner import run as run_scenario
    from vic.demos.trajectory import DemoError
    from vic.learning.schedule import ScheduleError
    from vic.scenario import ScenarioError, load

    try:
        scenario = load(scenario_file)
    except ScenarioError as exc:
        fail(str(exc))
    n = int(round(scenario.duration / scenario.step))
    with click.progressbar(length=n, label=f"{scenario.name}", file=sys.stderr) as bar:
        done = [0]

        def progress(steps: int) -> None:
            bar.update(steps - done[0])
            done[0] = steps
        try:
            summary = run_scenario(scenario, fmi=int(fmi), output=out, gui=gui, progress=progress)
        except (DemoError, ScheduleError, ExportError, ControllerError, RuntimeError) as exc:
            fail(str(exc), 1)
        except OSError as exc:
            fail(f"cannot write the run's files: {exc}", 1)
        progress(summary.steps)
    click.echo(summary.text())
    if summary.stop_reason != "completed":
        fail(f"the run stopped early ({summary.stop_reason}); the log holds what ran", 1)


@main.command()
@click.argument("log_file", type=click.Path())
def info(log_file: str) -> None:
    """Describe a run's MCAP log: topics, rates, metadata and the run's summary."""
    log = _read_log(log_file)
    meta = log.metadata
    click.echo(f"log        {log.path}")
    click.echo(f"scenario   {meta.get('scenario_path', '?')}")
    click.echo(f"vic        {meta.get('vic_version', '?')}, FMI {meta.get('fmi_version', '?')}, "
               f"FMU sha256 {meta.get('fmu_sha256', '?')[:16]}")
    click.echo(f"stopped    {meta.get('stop_reason', '?')}")
    click.echo("topics")
    for topic, count in sorted(log.counts.items()):
        times = log.times[topic]
        rate = (count - 1) / (times[-1] - times[0]) if count > 1 and times[-1] > times[0] else 0
        click.echo(f"  {topic:<20} {count:>7} messages" + (f", {rate:.0f} Hz" if rate else ""))
    summary = meta.get("summary", {})
    for key in ("duration", "real_time_factor", "tracking_rms_pos", "tracking_max_pos",
                "tracking_rms_ori", "saturated_steps", "min_clearance"):
        if key in summary:
            click.echo(f"{key:<18} {summary[key]}")


@main.command()
@click.argument("log_file", type=click.Path())
@click.option("-o", "--out", type=click.Path(file_okay=False), required=True,
              help="Folder for the PNG files.")
def plot(log_file: str, out: str) -> None:
    """Plot a run: stiffness (Fig. 5), TCP path against the reference (Figs. 6-7), torques."""
    from vic.plots import run_figures

    log = _read_log(log_file)
    for path in run_figures(log, out):
        click.echo(f"wrote {path}")


@main.command()
@click.argument("baseline", type=click.Path())
@click.argument("candidate", type=click.Path())
@click.option("--tolerances", type=click.Path(dir_okay=False), default=None,
              help="TOML file of tolerances (docs/compare.md).")
@click.option("--signals", "patterns", multiple=True,
              help="Compare only signals matching this glob (repeatable), e.g. '/joint_states.*'.")
@click.option("--report", type=click.Path(file_okay=False), default=None,
              help="Folder for report.html and report.json.")
@click.option("--all", "everything", is_flag=True, help="List passing signals too.")
def compare(baseline: str, candidate: str, tolerances: str | None, patterns: tuple,
            report: str | None, everything: bool) -> None:
    """Compare a candidate run's log with a baseline inside tolerance tubes.

    Exit 0: all pass; 1: a regression; 2: unusable input.
    """
    from vic.compare import report as reports
    from vic.compare.tube import InputError, Tolerances, load_tolerances
    from vic.compare.tube import compare as tube_compare

    base, cand = _read_log(baseline), _read_log(candidate)
    try:
        tols = load_tolerances(tolerances) if tolerances else Tolerances()
        result = tube_compare(base, cand, tols, list(patterns) or None)
    except InputError as exc:
        fail(str(exc))
    click.echo(reports.table(result, everything))
    if report:
        for path in reports.write(result, base, cand, report, (baseline, candidate)):
            click.echo(f"wrote {path}")
    sys.exit(0 if result.passed else 1)


@main.command()
@click.option("-o", "--out", type=click.Path(file_okay=False), default=None,
              help="Folder (default: tests/baselines of this checkout).")
def baselines(out: str | None) -> None:
    """Re-record the baselines: shortened runs of the shipped scenarios."""
    from vic.compare import baselines as b

    for path in b.record(out or b.FOLDER):
        click.echo(f"wrote {path}")


@main.command()
@click.option("-o", "--out", type=click.Path(file_okay=False), default="reproduction",
              show_default=True, help="Folder for the report and its figures.")
@click.option("--report-name", default="report.md", show_default=True,
              help="File name of the report inside the folder.")
def reproduce(out: str, report_name: str) -> None:
    """Run the paper's experiments and write a report of every claim, measured."""
    from vic.reproduce import reproduce as run_all

    report = run_all(out, report_name)
    for c in report.claims:
        click.echo(f"{'holds ' if c.holds else 'FAILS '} {c.claim}: {c.measured}")
    click.echo(f"wrote {out}/{report_name}")
