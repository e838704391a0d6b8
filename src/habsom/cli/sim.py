"""``habsom sim``: run a simulated trial to CSV, draw an environment, or publish a trial live."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from habsom import defaults
from habsom.cli import replay as _r
from habsom.cli._common import console, user_errors
from habsom.cli._options import pick
from habsom.cli.live import Distro, DistroChoice, DomainId, Interface, Peer, ScanType, ZenohMode
from habsom.sim.sensors import SonarModel
from habsom.sim.trial import run_trial as _run_trial

if TYPE_CHECKING:
    from habsom.io.stream import ScanStream
    from habsom.sim.trial import Trial

_JAZZY = DistroChoice(defaults.DISTRO)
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


Seed = Annotated[int, typer.Option(help="Seeds the start offset and the sonar noise.")]
LengthM = Annotated[float, typer.Option("--length-m", metavar="M", help="Distance to travel (m).")]
EveryM = Annotated[
    float | None,
    typer.Option(
        "--every-m",
        metavar="M",
        help=f"Present one scan per this many metres of travel. [default: {TRIAL_DEFAULTS['spacing_m']:g}]",
        show_default=False,
    ),
]
NoiseM = Annotated[
    float | None,
    typer.Option(
        "--noise-m",
        metavar="M",
        help=f"Sonar noise standard deviation (m). [default: {SonarModel().noise_m:g}]",
        show_default=False,
    ),
]


@sim_app.command("trial")
def trial(
    env: EnvArg,
    out: Annotated[Path, typer.Option("--out", help="CSV to write, one row per presented scan.")],
    seed: Seed = 0,
    length_m: LengthM = TRIAL_DEFAULTS["length_m"],
    every_m: EveryM = None,
    spacing_alias: Annotated[float | None, typer.Option("--spacing-m", hidden=True)] = None,
    noise_m: NoiseM = None,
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


Sent = Annotated[
    Path | None,
    typer.Option(
        "--out",
        help="Also write the trial as sent (readings as float32) to this CSV, as 'sim trial' "
        "writes one: 'habsom score' on it gives what 'habsom live' hears.",
    ),
]


@sim_app.command("publish")
def publish(
    env: EnvArg,
    to: _r.To,
    seed: Seed = 0,
    length_m: LengthM = TRIAL_DEFAULTS["length_m"],
    every_m: EveryM = None,
    noise_m: NoiseM = None,
    out: Sent = None,
    speed: _r.Speed = 1.0,
    fast: _r.Fast = False,
    scan_type: ScanType = "range",
    scan_topic: _r.ScanTopicOut = "/scan",
    odom_topic: _r.OdomOut = "/odom",
    wait_s: _r.WaitS = 60.0,
    max_scans: _r.MaxScans = None,
    domain_id: DomainId = 0,
    interface: Interface = "lo",
    peer: Peer = None,
    connect: _r.Connect = None,
    listen: _r.Listen = None,
    zenoh_mode: ZenohMode = "peer",
    distro: Distro = _JAZZY,
) -> None:
    """Publish a simulated trial on ROS 2 topics in real time: a robot for habsom live to hear.

    The simulated Nomad drives ENV at its speed (0.2 m/s: a scan every --every-m, 0.1 m, is
    one every 0.5 s; --speed 4 four times as fast) and each scan goes out as its sonar ring,
    one sensor_msgs/Range per sonar (frames sonar_0..sonar_15; --scan-type laser: one
    sensor_msgs/LaserScan), with a nav_msgs/Odometry before it, as 'habsom replay' sends a
    log. It waits --wait-s for a subscriber first. In two terminals:

    \b
        habsom sim publish A --to zenoh --out sent.csv
        habsom live --source zenoh --scan-type range --out live.csv --max-results 100
    """
    with user_errors():
        _publish(dict(locals()))


def _publish(p: dict[str, Any]) -> None:
    from habsom._atomic import check_outputs
    from habsom.sim import run_trial, write_trial_csv
    from habsom.sim.environment import SHIPPED

    _r.check_pace(p)
    out, env = p["out"], p["env"]
    if out is not None:
        check_outputs([out], inputs=[env if env not in SHIPPED else None])
    every = p["every_m"] if p["every_m"] is not None else TRIAL_DEFAULTS["spacing_m"]
    t = _as_sent(
        run_trial(env, p["seed"], length_m=p["length_m"], spacing_m=every, noise_m=p["noise_m"])
    )
    if out is not None:
        write_trial_csv(t, out)
    if t.collided:
        console.print("[yellow]warning:[/] the robot touched a wall or an object in this trial")
    what = f"{t.env_name} (simulated, seed {p['seed']}: {len(t)} scans)"
    _r.publish_stream(p, _trial_stream(t), what)


def _as_sent(t: Trial) -> Trial:
    """The trial with its readings as they travel (``float32``, ROS 2's type for ranges)."""
    from dataclasses import replace

    import numpy as np

    from habsom.preprocessing import ranges_to_inputs

    sent = t.ranges.astype(np.float32).astype(np.float64)
    return replace(t, ranges=sent, inputs=ranges_to_inputs(sent, t.max_range_m))


def _trial_stream(t: Trial) -> ScanStream:
    """A trial as a stream of scans, stamped at the simulated robot's speed from 0 (so the
    replay stamps them from this computer's clock, the steps between them kept)."""
    import numpy as np

    from habsom.io.log import ScanLog
    from habsom.io.stream import log_scans
    from habsom.sim.robot import RobotParams

    seconds = (t.distance_m - t.distance_m[0]) / RobotParams().speed_m_s
    log = ScanLog(
        t.ranges,
        "ranges",
        angles=SonarModel().angles,
        stamp_ns=np.round(seconds * 1e9).astype(np.int64),
        xy=np.column_stack([t.x_m, t.y_m]),
        distance_m=t.distance_m,
    )
    return log_scans(log)
