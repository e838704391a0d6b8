"""``habsom sim``: run a simulated trial to CSV, or draw an environment."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated

import typer

from habsom.cli._common import console, user_errors
from habsom.cli._options import pick
from habsom.sim.sensors import SonarModel
from habsom.sim.trial import run_trial as _run_trial

#: ``run_trial``'s own defaults, shown in the help instead of copies.
TRIAL_DEFAULTS = {
    k: p.default
    for k, p in inspect.signature(_run_trial).parameters.items()
    if p.default is not p.empty
}

sim_app = typer.Typer(
    help="The built-in Nomad 200 simulator: corridors A, B, A* and control (quote 'A*').",
    no_args_is_help=True,
    rich_markup_mode=None,
)

EnvArg = Annotated[str, typer.Argument(help="A, B, 'A*', control, or a TOML file.", metavar="ENV")]


@sim_app.command("trial")
def trial(
    env: EnvArg,
    out: Annotated[Path, typer.Option("--out", help="CSV to write, one row per presented scan.")],
    seed: Annotated[int, typer.Option(help="Seeds the start offset and the sonar noise.")] = 0,
    length_m: Annotated[
        float, typer.Option("--length-m", metavar="M", help="Distance to travel (m).")
    ] = TRIAL_DEFAULTS["length_m"],
    every_m: Annotated[
        float | None,
        typer.Option(
            "--every-m",
            metavar="M",
            help=f"Present one scan per this many metres of travel. [default: {TRIAL_DEFAULTS['spacing_m']:g}]",
            show_default=False,
        ),
    ] = None,
    spacing_alias: Annotated[float | None, typer.Option("--spacing-m", hidden=True)] = None,
    noise_m: Annotated[
        float | None,
        typer.Option(
            "--noise-m",
            metavar="M",
            help=f"Sonar noise standard deviation (m). [default: {SonarModel().noise_m:g}]",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Run one trial; write distance_m, x_m, y_m, heading_rad, sonar_0..sonar_15 (m), features.

    sonar_0 faces straight ahead; the numbering turns counter-clockwise seen from above
    (sonar_4 faces left, sonar_12 right), 22.5 degrees apart.
    """
    from habsom._atomic import check_outputs
    from habsom.sim import run_trial, write_trial_csv
    from habsom.sim.environment import SHIPPED

    with user_errors():
        check_outputs([out], inputs=[env if env not in SHIPPED else None])
        spacing = pick(every_m, spacing_alias, "--every-m", "--spacing-m")
        if spacing is None:
            spacing = TRIAL_DEFAULTS["spacing_m"]
        t = run_trial(env, seed=seed, length_m=length_m, spacing_m=spacing, noise_m=noise_m)
        write_trial_csv(t, out)
    if t.collided:
        console.print("[yellow]warning:[/] the robot touched a wall or an object in this trial")
    n_lab = sum(1 for lab in t.labels if lab)
    console.print(f"{t.env_name}: {len(t)} scans ({n_lab} with feature labels) -> {out}")


@sim_app.command("show")
def show(
    env: EnvArg,
    out: Annotated[Path, typer.Option("--out", help="PNG file to write.")],
    trial: Annotated[
        Path | None,
        typer.Option("--trial", help="A trial CSV (from 'sim trial') to draw; else one is run."),
    ] = None,
    scan: Annotated[
        int | None, typer.Option(help="Scan whose sonar cones to draw (default: first door).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the trial run when --trial is absent.")] = 0,
) -> None:
    """Draw the map, the route, the features and the sonar cones at one scan."""
    from habsom._atomic import check_outputs, figure_path
    from habsom.sim import load_environment, read_trial_csv, run_trial
    from habsom.sim.environment import SHIPPED
    from habsom.viz.environment import plot_environment

    with user_errors():
        out = figure_path(out)
        check_outputs([out], inputs=[trial, env if env not in SHIPPED else None])
        environment = load_environment(env)
        t = read_trial_csv(trial) if trial else run_trial(environment, seed=seed)
        if trial and t.env_name != environment.name:
            recorded = f"in {t.env_name!r}" if t.env_name else "in an unrecorded environment"
            console.print(
                f"[yellow]warning:[/] {trial} was recorded {recorded}, drawn here on "
                f"{environment.name!r}: its route and features may not fit this map",
                highlight=False,
                soft_wrap=True,
            )
        chosen = plot_environment(environment, out, trial=t, scan=scan)
    console.print(f"wrote {out} (cones at scan {chosen})")
