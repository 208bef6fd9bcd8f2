"""vic-run: the command line of vic (also `python -m vic`).

Every error vic raises carries its exit code (vic.errors): 2 for bad input, 1 for a run, a
build or a comparison that failed. They are printed here, in one place, as one line.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

from vic import stop as _stop

if Path(sys.argv[0]).name in ("vic-run", "__main__.py"):  # the command line, not an import
    _stop.hold_early_signals()  # a signal while click and vic import is seen when main() starts

import click  # noqa: E402

import vic  # noqa: E402
from vic import numbers, outputs  # noqa: E402
from vic.errors import InputError, Interrupted, Regression, RunError, VicError  # noqa: E402
from vic.stop import Stopped  # noqa: E402

CHECKOUT = click.option("--checkout", type=click.Path(file_okay=False), default=None,
                        help="The vic checkout to write into (default: the one vic runs from).")


class Number(click.ParamType):
    """An option's number, checked against a vic.numbers.Range (NaN never passes; click's
    FloatRange lets it through)."""

    def __init__(self, allowed: numbers.Range):
        self.allowed = allowed
        self.name = "integer" if allowed.integer else "number"

    def convert(self, value, param, ctx):
        try:
            return numbers.read(value, self.allowed)
        except ValueError as exc:
            self.fail(str(exc), param, ctx)


class Point(click.ParamType):
    """A point x,y,z (m): three finite numbers, comma-separated."""

    name = "x,y,z"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        parts = str(value).split(",")
        try:
            point = tuple(numbers.read(v.strip(), numbers.Range(-1e3, 1e3)) for v in parts)
        except ValueError as exc:
            self.fail(f"{value!r}: {exc}", param, ctx)
        if len(point) != 3:
            self.fail(f"{value!r}: expected 3 numbers x,y,z (m), got {len(point)}", param, ctx)
        return point


def number(*decls, allowed: numbers.Range, help: str, **kwargs):
    """A click option taking a number in `allowed`; its range is stated in --help."""
    return click.option(*decls, type=Number(allowed), help=f"{help} ({allowed.text()})",
                        **kwargs)


def _exit_now(code: int) -> None:
    """End the process with `code` at once, its output flushed. A signal can stop vic inside
    a native extension's work (CasADi, PyBullet, a compile's threads); Python's finalization
    then ran their C++ destructors into a state that aborted the interpreter now and then
    (seen once in CI: "Fatal Python error: PyThreadState_Get ... finalizing", exit -6, after
    the one-line error). Everything vic writes is finished or removed before this point."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


class _Group(click.Group):
    """vic's errors and files that cannot be written end any command with one line; so do
    click's usage errors, and a signal at any time, start-up included (exit 128 + N)."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True,
             **extra):
        try:
            with _stop.stopping_at_once():
                rv = super().main(args, prog_name, complete_var, standalone_mode=False,
                                  **extra)
            code = rv if isinstance(rv, int) else 0
        except click.ClickException as exc:
            code = self._usage_error(exc)
        except click.Abort:  # end of input at a prompt
            click.echo("Error: aborted", err=True)
            code = 1
        except Stopped as exc:
            click.echo(f"Error: {exc}; nothing was left half-written", err=True)
            code = 128 + exc.signum
        if standalone_mode:
            if args is None:  # the process's own command line: its work is done, and a
                _stop.ignore_signals()  # signal while Python exits must not hide its code
                if code >= 128:  # stopped by a signal, everything cleaned up already: leave
                    _exit_now(code)  # without finalizing native extensions mid-stop
            sys.exit(code)
        return code

    @staticmethod
    def _usage_error(exc: click.ClickException) -> int:
        where = f" (see '{exc.ctx.command_path} -h')" if getattr(exc, "ctx", None) else ""
        click.echo(f"Error: {exc.format_message()}{where}", err=True)
        return exc.exit_code

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except VicError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(exc.exit_code)
        except Stopped as exc:  # a signal before a run's loop began: nothing was logged
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(128 + exc.signum)
        except BrokenPipeError:  # the reader of our output went away (`| head`): stop quietly
            ctx.exit(1)
        except OSError as exc:  # reading is checked where files are read: this is writing
            if stopped := _stop.stopped_within(exc):
                raise stopped from None
            where = f"{exc.filename}: " if exc.filename else ""
            click.echo(f"Error: {where}cannot write: {exc.strerror or exc}", err=True)
            ctx.exit(1)
        except Exception as exc:
            if stopped := _stop.stopped_within(exc):  # a signal inside a C extension
                raise stopped from None
            raise


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(vic.__version__, prog_name="vic-run")
def main() -> None:
    """Learn variable impedance from demonstration and test it in co-simulation.

    Exit codes: 0 success, 1 a run, a build or a comparison failed, 2 bad input,
    128 + N a signal N stopped a run (SIGINT 130, SIGTERM 143, SIGHUP 129).
    """


def _scenario(name_or_path: str):
    from vic.scenario import load

    return load(name_or_path)


def _log_path(name_or_path: str) -> str:
    """A log file, or the default log of the shipped scenario of that name."""
    from vic import resources

    if not Path(name_or_path).exists() and name_or_path in resources.shipped_scenarios():
        return str(_scenario(name_or_path).output)
    return name_or_path


def _read_log(name_or_path: str, steps: bool = True):
    """A log; one without a step (a run stopped before its first, a recovered stub) is bad
    input unless `steps` is False."""
    from vic.logs.reader import LogError, read

    log = read(_log_path(name_or_path))
    if steps and not len(log.t):
        raise LogError(f"{log.path}: the log holds no control step (its run stopped before "
                       "the first): nothing to show")
    return log


@main.command()
@CHECKOUT
@click.option("-o", "--out", type=click.Path(file_okay=False), default=None,
              help="Folder to write into (default: fmu_src/generated of the checkout, and "
                   "plant/fmu_src/generated for the plant; with -o, DIR and DIR/plant).")
@click.option("--check", is_flag=True, help="Only check that the folders are up to date.")
def codegen(checkout: str | None, out: str | None, check: bool) -> None:
    """Generate the C of the WAM model, the torque laws and the contract, and of the plant's
    dynamics, with CasADi."""
    from vic import checkout as repo
    from vic.controller import codegen as gen
    from vic.plant import codegen as plant_gen

    root = None if out else repo.find(checkout)
    folders = ((gen, Path(out) if out else root / "fmu_src" / "generated"),
               (plant_gen, Path(out) / "plant" if out else root / "plant" / "fmu_src" / "generated"))
    for generator, folder in folders:
        if check:
            stale = generator.stale_files(folder)
            if stale:
                raise RunError(f"{folder}: out of date: {', '.join(stale)}; run `vic-run codegen`")
            click.echo(f"{folder}: up to date")
            continue
        for path in generator.write(folder):
            click.echo(f"wrote {path}")


@main.group(invoke_without_command=True)
@click.pass_context
def scenarios(ctx) -> None:
    """List the shipped scenarios (or copy them: `scenarios copy DIR`)."""
    if ctx.invoked_subcommand is None:
        for name in _shipped():
            click.echo(f"{name:<18} {_scenario(name).description}")


def _shipped() -> dict:
    from vic import resources

    return resources.shipped_scenarios()


@scenarios.command("copy")
@click.argument("folder", type=click.Path(file_okay=False))
@click.option("--force", is_flag=True, help="Overwrite files that exist already.")
def scenarios_copy(folder: str, force: bool) -> None:
    """Write editable copies of the shipped scenarios, sweeps and demonstrations to FOLDER."""
    import shutil

    from vic import resources

    source, target = resources.scenarios(), Path(folder)
    files = [p.relative_to(source) for p in sorted(source.rglob("*"))
             if p.is_file() and (p.suffix in (".toml", ".csv"))]
    existing = [str(target / f) for f in files if (target / f).exists()]
    if existing and not force:
        raise InputError(f"{existing[0]} exists already ({len(existing)} files would be "
                         "overwritten); give --force to overwrite them")
    for f in files:
        with outputs.writing(target / f, [source / f]) as partial:
            shutil.copyfile(source / f, partial)
    scenarios = sum(len(f.parts) == 1 and f.suffix == ".toml" for f in files)
    sweeps = sum(f.parts[0] == "sweeps" for f in files)  # (demos/ hold mouths.toml files too)
    click.echo(f"wrote {scenarios} scenarios, {sweeps} sweeps and "
               f"{sum(f.suffix == '.csv' for f in files)} demonstrations to {target}")


@main.command()
def robots() -> None:
    """List the shipped robots: name, joints, reach, where their numbers come from."""
    from vic.model.robots import SHIPPED

    for robot in SHIPPED.values():
        click.echo(f"{robot.name:<7} {len(robot.joint_names)} joints, reach {robot.reach:.2f} m "
                   f"(base to TCP, at most): {robot.source}")


@main.group()
def demos() -> None:
    """Demonstrations of the give-water task."""


@demos.command("generate")
@click.option("-o", "--out", type=click.Path(file_okay=False), required=True,
              help="Folder to write the demonstration CSV files into.")
@number("-n", "--count", allowed=numbers.Range(2, 10_000, integer=True), default=20,
        show_default=True, help="Demonstrations to write")
@number("--seed", allowed=numbers.SEED, default=0, show_default=True,
        help="Seed of the random variation")
@click.option("--robot", type=click.Choice(["wam", "panda"]), default="wam", show_default=True,
              help="The robot whose workspace and grasp the task is laid out for.")
@click.option("--anywhere", is_flag=True,
              help="The person anywhere in a +-10 cm box, laid out where the robot reaches "
                   "all of it (the WAM's; docs/learning.md).")
@number("--mouth-region", allowed=numbers.Range(0, 0.5), default=None,
        help="Half-width of the box the person's mouth is drawn in, per axis, m (default 0: "
             "the same mouth in every demonstration; 0.1 with --anywhere)")
def demos_generate(out: str, count: int, seed: int, robot: str, anywhere: bool,
                   mouth_region: float | None) -> None:
    """Write a seeded set of synthetic give-water demonstrations (and mouths.toml: the
    person's mouth in each)."""
    import dataclasses

    from vic.demos.give_water import ANYWHERE, TASKS, write_set

    if anywhere and robot not in ANYWHERE:
        raise click.UsageError(f"--anywhere: no layout for the {robot} yet (only for: "
                               f"{', '.join(ANYWHERE)})")
    task = (ANYWHERE if anywhere else TASKS)[robot]
    if mouth_region is not None:
        task = dataclasses.replace(task, mouth_region=(mouth_region,) * 3)
    paths = write_set(out, count, seed, task)
    click.echo(f"wrote {len(paths) - 1} demonstrations and their mouths to {out}")


@demos.command("from-log")
@click.argument("log_file")
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="Demonstration CSV file to write.")
@number("--every", allowed=numbers.Range(1, 1_000_000, integer=True), default=20,
        show_default=True, help="Keep every N-th control step (20: 50 Hz at 1 kHz)")
def demos_from_log(log_file: str, out: str, every: int) -> None:
    """Save the TCP trajectory of a logged run as a demonstration."""
    import numpy as np

    from vic.demos.trajectory import Trajectory, load, save

    outputs.check(out, [_log_path(log_file)], what="demonstration")
    log = _read_log(log_file)
    if len(log.t) < 10 * every:
        raise InputError(f"{log_file}: {len(log.t)} steps logged, too few for a demonstration")
    keep = slice(0, None, every)
    quat = log.ee_quat[keep] / np.linalg.norm(log.ee_quat[keep], axis=1, keepdims=True)
    save(Trajectory(log.t[keep] - log.t[0], log.ee_pos[keep], quat), out)
    if Path(out).is_file():  # (not a device or a FIFO written through)
        load(out)  # what we wrote passes the loader's checks
    click.echo(f"wrote {out} ({len(quat)} samples)")


def _inputs(source: str) -> list:
    """The files a command given a scenario, a folder or a file as SOURCE reads."""
    if Path(source).exists() and (Path(source).is_dir() or Path(source).suffix != ".toml"):
        return [source]
    return list(_scenario(source).inputs)


def _demonstrations(source: str, robot_name: str | None):
    """Trajectories from a demonstration folder, or from the demonstrations of a scenario,
    and the robot they are for: the scenario's, else `robot_name` (default the WAM)."""
    from vic.demos.trajectory import load_folder

    if Path(source).is_dir():
        return load_folder(source), _shipped_robot(robot_name)
    scenario = _scenario(source)
    if robot_name is not None:
        raise InputError(f"{source}: --robot is for a folder; the scenario names its robot "
                         f"([robot], here {scenario.robot.name!r})")
    if scenario.demonstrations is None:
        raise InputError(f"{scenario.path}: the scenario names a schedule ({scenario.schedule}), "
                         "not demonstrations to fit")
    return load_folder(scenario.demonstrations), scenario.robot


def _shipped_robot(name: str | None):
    from vic.model.robots import SHIPPED

    if (name or "wam") not in SHIPPED:
        raise click.BadParameter(f"unknown robot {name!r} (shipped: {', '.join(SHIPPED)})",
                                 param_hint="'--robot'")
    return SHIPPED[name or "wam"]


ROBOT = click.option("--robot", "robot_name", default=None, metavar="NAME",
                     help="The shipped robot it is for (`vic-run robots`; default: the "
                          "scenario's, else wam): its gains (docs/fmu.md).")


@main.command()
@click.argument("source")
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="Schedule file to write.")
@number("--period", allowed=numbers.PERIOD, default=0.1, show_default=True,
        help="Sample time of the schedule, s; at least 2 samples over the demonstrations")
@click.option("--r", "latent", type=click.IntRange(1, 6), default=None,
              help="Latent dimension (default: the 95 % singular-value rule).")
@number("--keep", allowed=numbers.Range(0, 1, open_low=True), default=0.95,
        show_default=True, help="Information the rule keeps")
@number("--scalar-samples", allowed=numbers.Range(0, numbers.MAX_SCALAR_SAMPLES, integer=True),
        default=0, show_default=True,
        help="Samples for the quaternion scalar part's covariance (0: linearised)")
@number("--apparent-mass", allowed=numbers.Range(0, 1e4, open_low=True), default=None,
        help="M of the position block in the stability check, kg (default: the damping "
             "design's, the WAM's 3 kg)")
@number("--apparent-inertia", allowed=numbers.Range(0, 1e4, open_low=True), default=None,
        help="M of the orientation block in the stability check, kg m^2 (default: the "
             "damping design's, the WAM's 0.0005)")
@click.option("--limit-stiffness-rate", is_flag=True,
              help="Cut the rises of K(t) so that the Kronander-Billard condition holds.")
@click.option("--mouth", type=Point(), default=None,
              help="Condition the ProMP on the person's mouth at x,y,z (m, base frame): the "
                   "TCP there while drinking (docs/learning.md).")
@number("--mouth-sd", allowed=numbers.Range(0, 1, open_low=True), default=0.002,
        show_default=True, help="Standard deviation of each via-point at the mouth, m")
@ROBOT
def fit(source: str, out: str, period: float, latent: int | None, keep: float,
        scalar_samples: int, apparent_mass: float | None, apparent_inertia: float | None,
        limit_stiffness_rate: bool, mouth: tuple | None, mouth_sd: float,
        robot_name: str | None) -> None:
    """Fit ProMP, DR-ProMP and the stiffness schedule to demonstrations.

    SOURCE is a folder of demonstration files, a scenario file or a shipped scenario's name
    (its demonstrations).
    """
    from vic.learning.fit import fit_schedule
    from vic.learning.options import FitOptions
    from vic.learning.schedule import save
    from vic.learning.stability import schedule_checks

    inputs = _inputs(source)
    outputs.check(out, inputs, what="schedule")
    trajectories, robot = _demonstrations(source, robot_name)
    options = FitOptions.for_robot(robot, period=period, r=latent, keep=keep,
                          scalar_samples=scalar_samples, apparent_mass=apparent_mass,
                          apparent_inertia=apparent_inertia,
                          limit_stiffness_rate=limit_stiffness_rate, mouth=mouth,
                          mouth_sd=mouth_sd)
    schedule = fit_schedule(trajectories, options)
    save(schedule, out, inputs)
    ratio = schedule.meta["information_ratio"][schedule.r - 1]
    click.echo(f"fitted {len(trajectories)} demonstrations: r = {schedule.r} "
               f"({100 * ratio:.1f} % of the singular values), {len(schedule.t)} samples "
               f"every {period} s; wrote {out}")
    if mouth is not None:
        click.echo(f"conditioned on the mouth at ({', '.join(f'{v:g}' for v in mouth)}) m "
                   f"while drinking (phases {options.drinking[0]:g}-{options.drinking[1]:g})")
    mass, inertia = options.check_masses()
    click.echo(f"Kronander-Billard condition (stability with varying K and D; M = {mass:g} kg, "
               f"{inertia:g} kg m^2):")
    limited = schedule.meta.get("stiffness_rate_limited")
    for k, check in enumerate(schedule_checks(schedule.t, schedule.kp, schedule.kd, mass,
                                              inertia)):
        cut = f" (dK/dt cut at {limited['samples_cut'][k]} samples)" if limited else ""
        click.echo(f"  {check.text()}{cut}")


@main.command()
@click.argument("source")
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="FMU file to write.")
@click.option("--fmi", type=click.Choice(["3", "2"]), default="3", show_default=True,
              help="FMI version.")
@ROBOT
def export(source: str, out: str, fmi: str, robot_name: str | None) -> None:
    """Build the controller FMU with a schedule inside (resources/schedule.vics).

    SOURCE is a schedule file, or a scenario file or a shipped scenario's name (its
    schedule, fitted if it names demonstrations; its robot).
    """
    import tempfile

    from vic.controller.export import export as build
    from vic.learning.schedule import load

    outputs.check(out, _inputs(source), what="FMU")
    with tempfile.TemporaryDirectory() as tmp:
        schedule_file = Path(source)
        if schedule_file.is_file() and schedule_file.suffix != ".toml":
            robot = _shipped_robot(robot_name)
        else:
            from vic.cosim.runner import prepare_schedule

            scenario = _scenario(source)
            if robot_name is not None:
                raise InputError(f"{source}: --robot is for a schedule file; the scenario "
                                 f"names its robot ([robot], here {scenario.robot.name!r})")
            robot = scenario.robot
            schedule_file = prepare_schedule(scenario, Path(tmp) / "s.vics")
        load(schedule_file)
        path = build(schedule_file, out, int(fmi), robot=robot)
    click.echo(f"wrote {path} (FMI {fmi}.0 co-simulation)")


@main.command("export-plant")
@click.argument("scenario", required=False)
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="FMU file to write.")
@click.option("--fmi", type=click.Choice(["3", "2"]), default="3", show_default=True,
              help="FMI version.")
@click.option("--scalar", is_flag=True,
              help="FMI 3 with one variable per element (q[1]..q[N], as FMI 2 names them), "
                   "which SSP 1.0 can connect; default: arrays.")
@click.option("--robot", "robot_name", default=None, metavar="NAME",
              help="The shipped robot (`vic-run robots`; default: the scenario's, else wam).")
def export_plant(scenario: str | None, out: str, fmi: str, scalar: bool,
                 robot_name: str | None) -> None:
    """Build the plant FMU: the arm of SCENARIO's robot (a scenario file or a shipped
    scenario's name; or --robot) under joint torques and a wrench at its TCP
    (docs/plant-fmu.md)."""
    from vic.plant.export import export_plant as build

    if scenario is not None and robot_name is not None:
        raise click.UsageError("give a scenario or --robot, not both")
    robot = _scenario(scenario).robot if scenario else _shipped_robot(robot_name)
    if scalar and fmi != "3":
        raise click.UsageError("--scalar is for FMI 3 (FMI 2's variables are scalars)")
    outputs.check(out, _inputs(scenario) if scenario else [], what="FMU")
    path = build(out, int(fmi), robot, scalar=scalar)
    click.echo(f"wrote {path} (FMI {fmi}.0 co-simulation, the {robot.title})")


@main.command("export-system")
@click.argument("scenario")
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="SSP file to write (.ssp).")
@click.option("--fmi", type=click.Choice(["3", "2"]), default="2", show_default=True,
              help="FMI version of both FMUs (FMI 3 ones with scalar variables).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Set a key of the scenario, as `vic-run run --set`; repeatable.")
def export_system(scenario: str, out: str, fmi: str, overrides: tuple) -> None:
    """Write the whole loop of SCENARIO as an SSP 1.0 archive: the controller FMU and the
    plant FMU wired together, the scenario's values as parameters (docs/ssp.md)."""
    from vic.scenario import load
    from vic.workflows.system import export_system as build

    loaded = load(scenario, overrides)
    if Path(out).suffix != ".ssp":
        raise click.BadParameter(f"{out}: an SSP file's name ends in .ssp", param_hint="'-o'")
    path = build(loaded, out, int(fmi))
    click.echo(f"wrote {path} (SSP 1.0: controller and plant, FMI {fmi}.0)")


@main.command("plot-stiffness")
@click.argument("schedule_files", nargs=-1, required=True, type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="PNG file to write.")
def plot_stiffness(schedule_files: tuple, out: str) -> None:
    """Plot the column norms of K_P over time, as the paper's Fig. 5 (several schedules:
    overlaid, labelled by file name)."""
    from vic.learning.schedule import load
    from vic.plots import stiffness_norms

    outputs.check(out, schedule_files, what="figure")
    stiffness_norms({Path(f).stem: load(f) for f in schedule_files}, out)
    click.echo(f"wrote {out}")


@main.command()
@click.argument("scenario")
@click.option("-o", "--out", type=click.Path(dir_okay=False), default=None,
              help="MCAP log to write (default: the scenario's output, runs/NAME.mcap).")
@click.option("--fmi", type=click.Choice(["3", "2"]), default="3", show_default=True,
              help="FMI version of the controller FMU.")
@click.option("--gui", is_flag=True, help="Show PyBullet's window.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Set a key of the scenario (a key path as sweeps name them, e.g. "
                   "controller.k_avoid=300 or obstacles[0].position[1]=0.03; the value is "
                   "TOML); repeatable. The log's metadata records them.")
@click.option("--plant", type=click.Choice(["pybullet", "fmu"]), default=None,
              help="The plant: PyBullet's arm, or the same arm as a plant FMU (no contact; "
                   "docs/plant-fmu.md). Default: the scenario's [plant] kind, else pybullet.")
def run(scenario: str, out: str | None, fmi: str, gui: bool, overrides: tuple,
        plant: str | None) -> None:
    """Run a scenario (a file, or a shipped scenario's name): the controller FMU and the
    arm (PyBullet's, or the plant FMU), logged to MCAP."""
    from vic.scenario import load
    from vic.stop import stop_on_signals
    from vic.workflows.run import check_outputs
    from vic.workflows.run import run as run_scenario

    if plant is not None:  # as a key of the scenario: checked, and in the log's metadata
        overrides = (*overrides, f'plant.kind="{plant}"')
    loaded = load(scenario, overrides)
    if gui and loaded.plant == "fmu":
        raise click.UsageError("--gui shows PyBullet's window: it needs the PyBullet plant, "
                               "not the plant FMU")
    check_outputs(loaded, Path(out) if out else loaded.output)  # before the progress bar
    n = numbers.steps(loaded.duration, loaded.step)
    with stop_on_signals() as stop, click.progressbar(length=n, label=f"{loaded.name}",
                                                      file=sys.stderr) as bar:
        done = [0]

        def progress(steps: int) -> None:
            bar.update(steps - done[0])
            done[0] = steps
        summary = run_scenario(loaded, fmi=int(fmi), output=out, gui=gui, progress=progress,
                               stop=stop)
        progress(summary.steps)
    click.echo(summary.text())
    held = f"the log holds the {summary.steps} steps that ran ({summary.duration:.3f} s)"
    if stop.signum:
        raise Interrupted(f"{summary.output}: interrupted by {stop.name}; {held}", stop.signum)
    if summary.stop_reason != "completed":
        raise RunError(f"{summary.output}: the run stopped early ({summary.stop_reason}); {held}")


@main.command()
@click.argument("log_file")
def info(log_file: str) -> None:
    """Describe a run's MCAP log (a file, or a shipped scenario's name for its default log):
    topics, rates, metadata and the run's summary."""
    log = _read_log(log_file, steps=False)
    meta = log.metadata
    click.echo(f"log        {log.path}")
    click.echo(f"scenario   {meta.get('scenario_path', '?')}")
    import json

    try:
        robot = json.loads(meta.get("robot", "{}"))
        joints = f"{log.q.shape[1]} joints" if len(log.q) else "no joint states"
        click.echo(f"robot      {robot['name']}, {joints} ({robot['base_link']} to "
                   f"{robot['tool_link']})")
    except (ValueError, KeyError, TypeError):
        click.echo("robot      wam (a log from before the robot was logged)")
    click.echo(f"vic        {meta.get('vic_version', '?')}, FMI {meta.get('fmi_version', '?')}, "
               f"FMU sha256 {meta.get('fmu_sha256', '?')[:16]}")
    click.echo(f"stopped    {meta.get('stop_reason', '?')}")
    click.echo(f"plant      {meta.get('plant', 'pybullet')}")
    if "overrides" in meta:
        click.echo(f"--set      {' '.join(json.loads(meta['overrides']))}")
    if "complete_steps" in meta:
        recovered = ", recovered" if meta.get("recovered") == "true" else ""
        click.echo(f"complete   {meta['complete_steps']} steps{recovered}")
    click.echo("topics")
    for topic, count in sorted(log.counts.items()):
        times = log.times[topic]
        rate = (count - 1) / (times[-1] - times[0]) if count > 1 and times[-1] > times[0] else 0
        click.echo(f"  {topic:<20} {count:>7} messages" + (f", {rate:.0f} Hz" if rate else ""))
    summary = meta.get("summary", {})
    for key in ("duration", "real_time_factor", "tracking_rms_pos", "tracking_max_pos",
                "tracking_rms_ori", "saturated_steps", "min_clearance", "min_arm_clearance",
                "arm_clearance_part", "contact_steps", "peak_contact_force",
                "stiffness_energy", "mouth_outside", "drinking_error_mean",
                "drinking_error_max", "drinking_stiffness"):
        if key in summary:
            click.echo(f"{key:<18} {summary[key]}")


@main.command()
@click.argument("broken", type=click.Path())
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="The finished log to write.")
def recover(broken: str, out: str) -> None:
    """Finish an unfinished log (a killed run, a full disk): every whole message kept."""
    from vic.logs.recover import recover as rebuild

    outputs.check(out, [broken], what="recovered log")
    vic = rebuild(broken, out)
    click.echo(f"wrote {out}: {vic['complete_steps']} steps, {float(vic['complete_until']):.3f} s "
               f"of the run (stopped: {vic['stop_reason']})")


@main.command()
@click.argument("log_file")
@click.option("-o", "--out", type=click.Path(file_okay=False), required=True,
              help="Folder for the PNG files.")
def plot(log_file: str, out: str) -> None:
    """Plot a run (a log file, or a shipped scenario's name for its default log): stiffness
    (Fig. 5), TCP path against the reference (Figs. 6-7), torques."""
    from vic.plots import run_figures

    for path in run_figures(_read_log(log_file), out):
        click.echo(f"wrote {path}")


def _size(ctx, param, value: str) -> tuple[int, int]:
    try:
        width, height = (int(x) for x in value.lower().split("x"))
    except ValueError:
        raise click.BadParameter(f"{value!r}: expected WIDTHxHEIGHT, e.g. 960x540") from None
    if not (16 <= width <= 7680 and 16 <= height <= 4320):
        raise click.BadParameter(f"{value!r}: width and height from 16 to 7680 x 4320 px")
    return width, height


@main.command()
@click.argument("log_file")
@click.option("-o", "--out", type=click.Path(dir_okay=False), required=True,
              help="GIF or MP4 (H.264) file to write.")
@number("--fps", allowed=numbers.Range(1, 120), default=30.0, show_default=True,
        help="Frames per second of video")
@click.option("--size", default="960x540", show_default=True, callback=_size,
              help="WIDTHxHEIGHT in pixels (both even).")
@click.option("--camera", "camera_name", default="oblique", show_default=True,
              help="oblique, front, side, top, or AZIMUTH,ELEVATION,DISTANCE (deg, deg, m).")
@number("--from", "start", allowed=numbers.FINITE, default=None, help="First frame's time, s")
@number("--to", "stop", allowed=numbers.FINITE, default=None, help="Last frame's time, s")
@number("--speed", allowed=numbers.Range(1e-3, 1e3), default=1.0, show_default=True,
        help=f"Seconds of the run per second of video; at most {numbers.MAX_FRAMES} frames")
def render(log_file: str, out: str, fps: float, size: tuple, camera_name: str,
           start: float | None, stop: float | None, speed: float) -> None:
    """Render a logged run to a GIF or an MP4 without a display, from the log alone: the WAM
    at the logged joints, obstacles, head, reference path, the TCP's trail, the stiffness
    ellipsoid and a caption with time, phase and mode."""
    from vic.render.camera import camera
    from vic.render.video import render as write
    from vic.stop import stop_on_signals

    outputs.check(out, [_log_path(log_file)], what="video")
    log, view = _read_log(log_file), camera(camera_name, *size)
    with stop_on_signals():
        try:
            count = write(log, out, view, fps, start, stop, speed)
        except Stopped as exc:
            name = signal.Signals(exc.signum).name
            raise Interrupted(f"{out}: the render was stopped by {name}; nothing was written",
                              exc.signum) from None
    click.echo(f"wrote {out}: {count} frames")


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
    from vic.compare.tube import Tolerances, load_tolerances
    from vic.compare.tube import compare as tube_compare

    if report:
        outputs.folder(report, what="report folder")
    base, cand = _read_log(baseline), _read_log(candidate)
    tols = load_tolerances(tolerances) if tolerances else Tolerances()
    result = tube_compare(base, cand, tols, list(patterns) or None)
    click.echo(reports.table(result, everything))
    if report:
        for path in reports.write(result, base, cand, report, (baseline, candidate)):
            click.echo(f"wrote {path}")
    if not result.passed:
        raise Regression(f"{len(result.failures)} of {len(result.verdicts)} signals left "
                         "their tolerance tubes")


@main.command()
@CHECKOUT
@click.option("-o", "--out", type=click.Path(file_okay=False), default=None,
              help="Folder (default: tests/baselines of the checkout).")
def baselines(checkout: str | None, out: str | None) -> None:
    """Re-record the baselines: shortened runs of the shipped scenarios."""
    from vic import checkout as repo
    from vic.workflows import baselines as b

    folder = Path(out) if out else repo.find(checkout) / b.FOLDER
    paths = b.record(folder)
    if not paths:
        raise RunError("no shipped scenario to record")
    for path in paths:
        click.echo(f"wrote {path}")


@main.command()
@CHECKOUT
@click.option("-o", "--out", type=click.Path(dir_okay=False), default=None,
              help="File (default: docs/foxglove_layout.json of the checkout).")
@ROBOT
def layout(checkout: str | None, out: str | None, robot_name: str | None) -> None:
    """Write the Foxglove layout that shows a run (the arm, obstacles, stiffness, tracking)."""
    from vic import checkout as repo
    from vic.logs import layout as foxglove_layout

    robot = _shipped_robot(robot_name)
    if robot_name not in (None, "wam") and not out:
        raise click.UsageError("the checkout's layout is the WAM's: give -o for another robot's")
    path = Path(out) if out else repo.find(checkout) / foxglove_layout.FILE
    with outputs.writing(path, what="layout") as partial:
        partial.write_text(foxglove_layout.text(robot))
    click.echo(f"wrote {path}")


@main.command()
@click.argument("log_file", metavar="RUN.mcap", type=click.Path(dir_okay=True))
@click.option("--viewer", type=click.Path(), default=None,
              help="A web viewer's folder (Lichtblick's static build); default $VIC_VIEWER.")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="Port on 127.0.0.1 (0: any free one).")
@click.option("--no-browser", is_flag=True, help="Print the URL only; open no browser.")
def view(log_file: str, viewer: str | None, port: int, no_browser: bool) -> None:
    """Open a run's log in a web viewer, with vic's layout: serve both from 127.0.0.1."""
    from vic.logs import viewer as web

    log = Path(log_file)
    web.check_log(log)
    folder = web.viewer_folder(viewer)
    layout = web.log_layout(log)
    path = log.with_suffix(".layout.json")
    if folder is None:
        web.write_layout(path, layout)
        click.echo(f"no viewer folder (give --viewer DIR or set ${web.ENVIRONMENT}); wrote "
                   f"{path}.\nOpen {log} in Foxglove (app or app.foxglove.dev: Open local "
                   "file) or Lichtblick desktop, then import that layout (the layout menu: "
                   "Import from file).")
        return
    server = web.Server(log.resolve(), folder, port, layout)
    click.echo(f"serving {log} and {folder} on http://{web.HOST}:{server.port} (Ctrl-C stops)")
    if not server.layout_placed:
        web.write_layout(path, layout)
        click.echo(f"{folder}/index.html has no default-layout placeholder: import {path} "
                   "in the viewer (the layout menu: Import from file)", err=True)
    click.echo(server.url)
    if not no_browser and web.display_available():
        import webbrowser

        webbrowser.open(server.url)
    try:
        server.serve()
    except Stopped as exc:
        raise Interrupted(f"stopped serving {log}", exc.signum) from None


@main.command()
@CHECKOUT
@click.option("-o", "--out", type=click.Path(file_okay=False), default="reproduction",
              show_default=True, help="Folder for the report and its figures.")
@click.option("--report-name", default="report.md", show_default=True,
              help="File name of the report inside the folder.")
@click.option("--docs", "into_docs", is_flag=True,
              help="Write docs/reproduction.md and docs/figures/ of the checkout instead.")
def reproduce(checkout: str | None, out: str, report_name: str, into_docs: bool) -> None:
    """Run the paper's experiments and write a report of every claim, measured."""
    from vic import checkout as repo
    from vic.workflows.reproduce import reproduce as run_all

    if into_docs:
        out, report_name = str(repo.find(checkout) / "docs"), "reproduction.md"
    report = run_all(out, report_name)
    for c in report.claims:
        for robot, (measured, holds) in c.measured.items():
            click.echo(f"{'holds ' if holds else 'FAILS '} {robot:<6} {c.claim}: {measured}")
    click.echo(f"wrote {Path(out) / report_name}")


@main.command()
@click.argument("sweep_file")
@click.option("-o", "--out", type=click.Path(), required=True,
              help="Folder of the results (with --point: the scenario file to write).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="A running Dask scheduler, e.g. tcp://host:8786 (default: "
                   "DASK_SCHEDULER_ADDRESS, else a LocalCluster).")
@number("--workers", allowed=numbers.Range(1, 256, integer=True), default=None,
        help="Worker processes of the LocalCluster (default: one per core)")
@click.option("--keep-logs", is_flag=True, help="Keep each run's MCAP log in OUT/logs/.")
@click.option("--in-process", is_flag=True,
              help="Run the points here, one after another, without Dask.")
@number("--point", allowed=numbers.Range(0, integer=True), default=None,
        help="Write the scenario of point K to OUT instead of running the sweep")
def sweep(sweep_file: str, out: str, scheduler: str | None, workers: int | None,
          keep_logs: bool, in_process: bool, point: int | None) -> None:
    """Run a sweep (a file, or a shipped sweep's name): many runs of a scenario on Dask, into
    a table (results.parquet, results.csv), figures and index.html in OUT."""
    from vic.stop import stop_on_signals
    from vic.sweeps import engine, results, spec
    from vic.sweeps.run import sweep as run_sweep

    loaded = spec.load(sweep_file)
    if point is not None:
        if point >= len(loaded.points):
            raise spec.SweepError(f"{loaded.path}: --point {point}: the sweep has "
                                  f"{len(loaded.points)} points (0 to {len(loaded.points) - 1})")
        chosen = loaded.points[point]
        where = ", ".join(f"{k} = {v!r}" for k, v in chosen.values.items())
        with outputs.writing(out, [loaded.path, loaded.base], what="scenario") as partial:
            partial.write_text(f"# point {point} of the sweep {loaded.path}: {where}\n"
                               + chosen.scenario.text)
        click.echo(f"wrote {out} (point {point}, id {chosen.id})")
        return
    if scheduler and workers:
        raise InputError("--workers sets the size of a LocalCluster; a cluster given by "
                         "--scheduler has the workers started on it")
    with stop_on_signals() as stop:
        try:
            outcome = run_sweep(loaded, Path(out), scheduler=scheduler, workers=workers,
                                keep_logs=keep_logs, in_process=in_process, stop=stop)
        except (Stopped, KeyboardInterrupt) as exc:
            signum = getattr(exc, "signum", 2)
            kept = len(results.table(loaded, engine.Store(Path(out)).read()))
            raise Interrupted(f"{out}: the sweep was stopped by "
                              f"{stop.name if stop.signum else 'SIGINT'}; its tables hold the "
                              f"{kept} runs that finished", signum) from None
    click.echo(results.text(loaded, outcome.rows))
    click.echo(f"{outcome.executed} runs executed, {outcome.skipped} found finished in {out}; "
               f"see {Path(out) / 'index.html'}")
    errors = sum(bool(r["error"]) for r in outcome.rows)
    if errors:
        raise RunError(f"{out}: {errors} of {len(outcome.rows)} runs failed with an error "
                       "(the table's error column says why)")
