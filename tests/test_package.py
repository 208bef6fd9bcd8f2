"""vic as one package: its layers, what importing it costs, shipped scenarios by name, and the
commands that need a checkout."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from vic.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
# The checkout's folders and the import names they install as (pyproject.toml).
FOLDERS = {"vic": "vic", "plant": "vic.plant", "cli": "vic.cli", "fmu_src": "vic.fmu_src",
           "scenarios": "vic.scenarios"}
# Lowest first: a module may import its own layer and the layers below, never one above.
LAYERS = (
    ("foundation", ("vic", "vic.errors", "vic.stop", "vic.numbers", "vic.outputs", "vic.resources",
                    "vic.cache", "vic.checkout",
                    "vic.plant", "vic.fmu_src", "vic.scenarios")),
    ("model", ("vic.model",)),
    # (the FMUs' generated C and the plant FMU)
    ("controller", ("vic.controller", "vic.plant.codegen", "vic.plant.contract",
                    "vic.plant.export")),
    ("learning and scenario", ("vic.demos", "vic.learning", "vic.scenario")),
    ("co-simulation", ("vic.cosim", "vic.plant.arm")),
    ("logs, comparison and rendering", ("vic.logs", "vic.compare", "vic.plots", "vic.render")),
    ("workflows", ("vic.workflows",)),
    ("sweeps", ("vic.sweeps",)),
    ("command line", ("vic.cli", "vic.__main__")),
)


def _modules() -> dict[str, Path]:
    out = {}
    for folder, package in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join([package, *parts])] = path
    return out


def _layer(module: str) -> int:
    """The layer of the longest prefix of `module` that a layer names."""
    best, layer = -1, None
    for k, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, layer = len(prefix), k
    assert layer is not None, f"{module} is in no layer"
    return layer


def _imports(module: str, path: Path) -> set[str]:
    """The vic modules `path` imports, at the top or inside functions."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)  # a submodule, or a name in base
    return {m for m in out if m == "vic" or m.startswith("vic.")}


def test_every_import_goes_down_the_layers():
    modules = _modules()
    assert "vic.plant.arm" in modules and "vic.cli.main" in modules
    upward = []
    for module, path in modules.items():
        for imported in _imports(module, path):
            if imported not in modules:  # a name inside a module: judge the module
                imported = imported.rpartition(".")[0]
            if _layer(imported) > _layer(module):
                upward.append(f"{module} ({LAYERS[_layer(module)][0]}) imports {imported} "
                              f"({LAYERS[_layer(imported)][0]})")
    assert not upward, "\n".join(upward)


def test_the_layer_check_sees_an_upward_import(tmp_path):
    path = tmp_path / "law.py"
    path.write_text("def f():\n    from vic.cosim.runner import simulate\n")
    imported = _imports("vic.controller.law", path)
    assert "vic.cosim.runner" in imported and _layer("vic.cosim.runner") > _layer("vic.controller")


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)


HEAVY = ("casadi", "scipy", "matplotlib", "pybullet", "fmpy", "foxglove", "mcap")


def test_the_command_line_and_scenario_checks_import_nothing_heavy():
    result = _python(
        "import sys\n"
        "from click.testing import CliRunner\n"
        "from vic.cli.main import main\n"
        "from vic.scenario import load\n"
        "for name in ('give_water', 'one_obstacle', 'push'): load(name)\n"
        "assert CliRunner().invoke(main, ['--help']).exit_code == 0\n"
        "assert CliRunner().invoke(main, ['scenarios']).exit_code == 0\n"
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))\n")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_importing_every_module_only_defines_things():
    modules = sorted(m for m in _modules() if m != "vic.__main__")
    result = _python(
        "import importlib, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "from vic.controller import contract\n"
        "print(contract._table.cache_info().currsize, 'matplotlib.pyplot' in sys.modules,"
        " 'pybullet' in sys.modules)\n")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # nothing printed, pybullet's banner included
    assert result.stdout.split() == ["0", "False", "False"]  # no URDF read, no backend, no pybullet


def test_python_dash_m_vic_is_vic_run():
    result = subprocess.run([sys.executable, "-m", "vic", "--version"], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0 and result.stdout.startswith("vic-run, version")


def test_shipped_scenarios_are_listed_by_name_with_their_descriptions():
    from vic import resources
    from vic.scenario import load

    result = CliRunner().invoke(main, ["scenarios"])
    assert result.exit_code == 0
    shipped = resources.shipped_scenarios()
    assert len(shipped) == 15 and "give_water" in shipped and "push_panda" in shipped
    for name in shipped:
        description = load(name).description
        assert description and f"{name:<18} {description}" in result.output


def test_a_name_resolves_from_any_folder_and_logs_under_it(tmp_path, monkeypatch):
    from vic.scenario import ScenarioError, load

    monkeypatch.chdir(tmp_path)
    scenario = load("one_obstacle")
    assert scenario.path == ROOT / "scenarios" / "one_obstacle.toml"
    assert scenario.output == tmp_path / "runs" / "one_obstacle.mcap"
    assert scenario.demonstrations.is_dir()
    assert load("one_obstacle.toml").path == scenario.path
    with pytest.raises(ScenarioError, match="not a shipped scenario.*give_water"):
        load("no_such_scenario")


def test_copies_of_the_shipped_scenarios_are_editable_and_resolve(tmp_path):
    from vic.scenario import load

    runner = CliRunner()
    result = runner.invoke(main, ["scenarios", "copy", str(tmp_path / "mine")])
    assert result.exit_code == 0, result.output
    assert "15 scenarios, 4 sweeps and 60 demonstrations" in result.output
    copy = tmp_path / "mine" / "push.toml"
    copy.write_text(copy.read_text().replace("duration = 11.0", "duration = 0.2"))
    scenario = load(copy)
    assert scenario.duration == 0.2
    assert scenario.demonstrations == tmp_path / "mine" / "demos" / "give_water"
    assert len(list(scenario.demonstrations.glob("*.csv"))) == 20
    from vic.sweeps import spec  # the copied sweeps sweep the copied scenarios

    swept = spec.load(tmp_path / "mine" / "sweeps" / "push_phase.toml")
    assert swept.base.resolve() == copy and swept.points[0].scenario.duration == 0.2
    again = runner.invoke(main, ["scenarios", "copy", str(tmp_path / "mine")])
    assert again.exit_code == 2 and "exists already" in again.output  # nothing overwritten
    assert "duration = 0.2" in copy.read_text()
    assert runner.invoke(main, ["scenarios", "copy", str(tmp_path / "mine"),
                                "--force"]).exit_code == 0
    assert "duration = 11.0" in copy.read_text()


def test_checkout_commands_find_the_checkout_or_say_why_not(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["codegen", "--check"])
    assert result.exit_code == 0 and "up to date" in result.output  # this checkout's
    for args in (["codegen"], ["baselines"], ["layout"], ["reproduce", "--docs"]):
        result = runner.invoke(main, [*args, "--checkout", str(tmp_path)])
        assert result.exit_code == 2, args
        assert f"{tmp_path}: not a vic checkout" in result.output, args
    assert list(tmp_path.iterdir()) == []  # nothing written
    out = tmp_path / "layout.json"
    result = runner.invoke(main, ["layout", "-o", str(out)])
    assert result.exit_code == 0 and json.loads(out.read_text())


def test_a_wheel_install_has_no_checkout(monkeypatch, tmp_path):
    from vic import checkout, resources
    from vic.errors import InputError

    assert checkout.find() == ROOT
    monkeypatch.setattr(resources, "fmu_sources", lambda: tmp_path / "site-packages" / "vic"
                        / "fmu_src")
    with pytest.raises(InputError, match="installed from a wheel"):
        checkout.find()


def test_a_warm_run_imports_no_casadi_in_the_runner(tmp_path):
    """The schedule, the FMU, the start configuration and the links' frame function come from
    the cache, so the runner's process needs no CasADi (the log's writer process loads it)."""
    code = ("import dataclasses, sys\n"
            "from vic.scenario import load\n"
            "from vic.workflows.run import run\n"
            f"scenario = dataclasses.replace(load('one_obstacle'), duration=0.3, "
            f"output=__import__('pathlib').Path({str(tmp_path / 'run.mcap')!r}))\n"
            "summary = run(scenario)\n"
            "print(summary.stop_reason, 'casadi' in sys.modules)\n")
    first = _python(code)  # fills the caches if needed
    assert first.returncode == 0, first.stderr
    warm = _python(code)
    assert warm.returncode == 0, warm.stderr
    assert warm.stdout.split() == ["completed", "False"]
    from vic.logs.reader import read

    assert len(read(tmp_path / "run.mcap").frames["wam_tool"]) == 30  # /tf still logged
