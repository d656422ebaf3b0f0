"""The ``mspsf`` command: the closed-form model table, one Monte Carlo tank, and the validation run."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from mspsf import cli_checks, job_budget
from mspsf.backend import BackendUnavailable
from mspsf.mc.tallies import DEFAULT_TALLIES, TALLY_NAMES
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium, PhaseFunction
from mspsf.store import content_key
from mspsf.version import code_version

DEFAULT_DISTANCES = (10.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 184.0)


def _number(text: str) -> float:
    """Parse a number such as ``1e6`` for argparse (the range is checked where the value is used)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _add_medium_arguments(parser: argparse.ArgumentParser, scattering_default: float | None) -> None:
    parser.add_argument("--absorption", "-a", type=float, default=0.0003, help="absorption a in 1/mm")
    parser.add_argument(
        "--scattering",
        "-b",
        type=float,
        default=scattering_default,
        required=scattering_default is None,
        help="scattering b in 1/mm",
    )
    parser.add_argument(
        "--g", type=float, default=None, help="Henyey-Greenstein mean cosine g (-1 < g < 1, default 0.9)"
    )
    parser.add_argument("--isotropic", action="store_true", help="isotropic phase function instead of HG")


def _medium(args: argparse.Namespace) -> Medium:
    if args.isotropic and args.g is not None:
        raise ValueError(f"--g = {args.g!r} has no effect with --isotropic; give one of them")
    phase: PhaseFunction = (
        Isotropic() if args.isotropic else HenyeyGreenstein(0.9 if args.g is None else args.g)
    )
    return Medium(args.absorption, args.scattering, phase)


def _command_model(args: argparse.Namespace) -> int:
    from mspsf import model

    medium = _medium(args)
    distances = np.asarray(args.distances, dtype=np.float64)
    theta2 = model.mean_square_angle(medium.phase)
    w_corrected = np.sqrt(model.spread_variance(distances, medium))
    w_raw = np.sqrt(model.spread_variance(distances, medium, correction=1.0))
    fwhm = model.spread_fwhm(distances, medium, shift=args.shift)
    short = np.sqrt(model.tessendorf_short_limit(distances, medium))
    long = np.sqrt(model.tessendorf_long_limit(distances, medium))
    b = medium.scattering
    shift = f"shift = {args.shift:g}/b = {args.shift / b:.4g} mm" if b > 0 else "no shift (b = 0)"
    print(
        f"medium: a = {medium.absorption:g} /mm, b = {b:g} /mm, {medium.phase!r}, "
        f"<theta^2> = {theta2:.5f} (eq. 2), {shift}"
    )
    header = ("S [mm]", "w eq.1 [mm]", "w 2/3 [mm]", "FWHM shifted", "w Tess. short", "w Tess. long")
    print("".join(f"{h:>15}" for h in header) + "  range")
    outside = w_corrected > distances
    for *row, out in zip(distances, w_raw, w_corrected, fwhm, short, long, outside, strict=True):
        print("".join(f"{value:>15.5g}" for value in row) + ("  outside" if out else ""))
    print("w: std of the beam cross-section in one lateral coordinate; FWHM = 2.35482 w(S - shift/b).")
    if b == 0:
        print("b = 0: no scattering, so no spread (w = 0); the long limit S/(2a) needs S >> l, here l = inf.")
    if outside.any():
        print(
            "outside: the model is outside its range there: the width exceeds the distance travelled "
            "(w > S), so the light is no longer a forward beam and the small-angle closed form does not "
            "apply (docs/model.md)."
        )
    return 0


def _add_tank_arguments(parser: argparse.ArgumentParser) -> None:
    from mspsf.scene import DEFAULT_TANK_HEIGHT, DEFAULT_TANK_WIDTH

    _add_medium_arguments(parser, scattering_default=None)
    parser.add_argument("--length", type=float, default=184.0, help="tank length along the beam, mm")
    parser.add_argument("--width", type=float, default=DEFAULT_TANK_WIDTH, help="tank extent in y, mm")
    parser.add_argument("--height", type=float, default=DEFAULT_TANK_HEIGHT, help="tank extent in z, mm")
    parser.add_argument(
        "--beam-radius",
        type=float,
        default=0.0,
        help="beam radius, mm (0: pencil beam; export-scene: default 1, > 0)",
    )
    parser.add_argument(
        "--density",
        default=None,
        help="heterogeneous tank: .npy array rho[ix, iy, iz] over the box (a and b become cross-sections)",
    )


def _tank(args: argparse.Namespace):
    from mspsf.scene import Beam, DensityGrid, Tank

    return Tank(
        _medium(args),
        length=args.length,
        width=args.width,
        height=args.height,
        beam=Beam(args.beam_radius),
        density=None if args.density is None else DensityGrid(cli_checks.density_array(args.density)),
    )


def _default_mc_name(args: argparse.Namespace) -> str:
    """``mc_<engine>_b<b>_<phase>_seed<seed>_<key>.nc``: the key hashes every option that changes the
    result (medium, tank, density file, photons, tallies, filter), so different runs never share a name."""
    phase = "iso" if args.isotropic else f"g{0.9 if args.g is None else args.g:g}"
    options = {k: v for k, v in vars(args).items() if k not in ("out", "quiet", "yes", "backend", "handler")}
    return f"mc_{args.engine}_b{args.scattering:g}_{phase}_seed{args.seed}_{content_key(options)[:8]}.nc"


def _command_mc(args: argparse.Namespace) -> int:
    from mspsf.mc import simulate
    from mspsf.mc.tallies import TallyGrid

    photons = cli_checks.count(args.photons, "--photons")
    seed = cli_checks.seed(args.seed)
    max_angle = cli_checks.max_angle(args.max_angle)
    filter_angles = tuple(cli_checks.max_angle(angle, "--filter-angles") for angle in args.filter_angles)
    out = cli_checks.writable_file(args.out or _default_mc_name(args), "--out")
    tank = _tank(args)
    TallyGrid().resolve(tank)
    job_budget.announce(
        job_budget.JobEstimate(
            f"mc: {photons:.3g} photons at b = {tank.medium.scattering:g} /mm, {args.engine} engine",
            job_budget.mc_seconds(tank, photons, args.engine),
        ),
        go_on=args.yes,
    )
    result = simulate(
        tank,
        photons=photons,
        seed=seed,
        tallies=args.tallies,
        max_angle=max_angle,
        backend=args.backend,
        progress=not args.quiet,
        engine=args.engine,
        max_events=args.max_events,
        filter_angles=filter_angles,
    )
    result.to_dataset().to_netcdf(out, engine="h5netcdf")
    print(
        f"{int(args.photons):,} photons, {result.events:,} scattering events in {result.seconds:.1f} s "
        f"({result.events / max(result.seconds, 1e-9) / 1e6:.1f} M events/s); saved {out}"
    )
    return 0


def _command_export_scene(args: argparse.Namespace) -> int:
    from mspsf.backend import require_backend
    from mspsf.mc.mitsuba_export import export_grid, write_scene_xml

    resolution = cli_checks.count(args.resolution, "--resolution", high=8192)
    spp = cli_checks.count(args.spp, "--spp", high=2**20)
    if not args.beam_radius > 0:
        raise ValueError(
            f"--beam-radius = {args.beam_radius!r} mm is not valid for an exported scene; valid: > 0 mm "
            "(camera rays never meet a pencil beam)"
        )
    out = cli_checks.writable_file(args.out, "--out")
    tank = _tank(args)
    export_grid(tank, resolution).resolve(tank)
    require_backend("llvm")
    path = write_scene_xml(tank, out, resolution=resolution, spp=spp)
    print(
        f"wrote {path}: the side view with volpath, radiance per unit beam power in 1/(mm^2 sr) "
        f"(render it with: mitsuba {path}; independent renders: mitsuba -D seed=N {path})"
    )
    return 0


def _command_render(args: argparse.Namespace) -> int:
    from mspsf.render.cli_job import main_render

    return main_render(args)


def _command_render_report(args: argparse.Namespace) -> int:
    from mspsf.runs.render_comparison import main_render_report

    return main_render_report(args)


def _command_sweep(args: argparse.Namespace) -> int:
    from mspsf.runs.sweep import main_sweep

    return main_sweep(args)


def _command_validate(args: argparse.Namespace) -> int:
    if args.update_reference:
        from mspsf.runs.reference_update import main_update_reference

        return main_update_reference(args)
    from mspsf.runs.validate_job import main_validate

    return main_validate(args)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mspsf`` command."""
    from mspsf.mc import DEFAULT_MAX_EVENTS
    from mspsf.render.cli_job import add_render_arguments
    from mspsf.runs.render_comparison import add_render_report_arguments
    from mspsf.runs.sweep import add_sweep_arguments
    from mspsf.runs.validate_job import add_validate_arguments

    parser = argparse.ArgumentParser(
        prog="mspsf",
        description="Validate the closed-form multiple-scattering PSF model (Premoze et al. 2004) "
        "against photon Monte Carlo. Lengths in mm, coefficients in 1/mm.",
    )
    parser.add_argument("--version", action="version", version=f"mspsf {code_version()}")
    parser.set_defaults(on_interrupt="nothing was saved")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    kept = "finished Monte Carlo batches are kept in the store: the same command resumes from them"

    model = commands.add_parser("model", help="table of the closed-form spread width vs distance")
    _add_medium_arguments(model, scattering_default=0.2)
    model.add_argument("--distances", "-S", type=float, nargs="+", default=list(DEFAULT_DISTANCES), help="mm")
    model.add_argument("--shift", type=float, default=8.0, help="onset shift in mean free paths (default 8)")
    model.set_defaults(handler=_command_model)

    mc = commands.add_parser("mc", help="run the photon Monte Carlo for one tank and save its dataset")
    _add_tank_arguments(mc)
    mc.add_argument("--photons", "-n", type=_number, default=1e6, help="photons to launch (e.g. 1e6)")
    mc.add_argument("--seed", type=int, default=0, help="random seed (integer >= 0)")
    mc.add_argument(
        "--tallies",
        nargs="+",
        default=list(DEFAULT_TALLIES),
        help=f"any of: {' '.join(TALLY_NAMES)} (radial ones: homogeneous tank, custom engine)",
    )
    mc.add_argument("--max-angle", type=float, default=5.0, help="slice direction filter, degrees (0: none)")
    mc.add_argument(
        "--filter-angles",
        type=float,
        nargs="+",
        default=[],
        help="the slice_filters tally's direction filters, degrees (0: none), from the same photons",
    )
    mc.add_argument(
        "--backend", choices=["llvm", "cuda"], default=None, help="default: $MSPSF_BACKEND or llvm"
    )
    mc.add_argument(
        "--max-events",
        type=int,
        default=DEFAULT_MAX_EVENTS,
        help=f"stop a photon after this many scattering events (default {DEFAULT_MAX_EVENTS}; counted)",
    )
    mc.add_argument(
        "--out", "-o", default=None, help="NetCDF file to write (default: a name from the options)"
    )
    mc.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    job_budget.add_yes_argument(mc)
    mc.add_argument(
        "--engine", choices=["custom", "mitsuba"], default="custom", help="Monte Carlo reference to run"
    )
    mc.set_defaults(handler=_command_mc, on_interrupt="nothing was saved (mc writes its file at the end)")

    export = commands.add_parser("export-scene", help="write the tank as a Mitsuba 3 XML scene")
    _add_tank_arguments(export)
    export.add_argument("--out", "-o", default="tank.xml", help="XML file to write")
    export.add_argument(
        "--resolution", type=int, default=256, help="side-view pixels along the tank (square pixels)"
    )
    export.add_argument("--spp", type=int, default=64, help="samples per pixel of the exported integrator")
    export.set_defaults(beam_radius=1.0)  # volpath needs a beam of finite width
    export.set_defaults(handler=_command_export_scene)

    validate = commands.add_parser(
        "validate",
        help="the main job: photon MC for several b, the paper's claims judged, a report, and the regression "
        "check (pass = the same as the reference run within both runs' statistics)",
        description="Run the validation and check it against the reference run. "
        "A pass means this run is the same as the reference run within both runs' statistics; it does "
        "not mean the paper is right (its claims are judged in the report's first table).",
    )
    add_validate_arguments(validate)
    validate.set_defaults(handler=_command_validate, on_interrupt=kept)

    sweep = commands.add_parser(
        "sweep", help="run the validation over a grid of media from a TOML file (local or on a Dask cluster)"
    )
    add_sweep_arguments(sweep)
    sweep.set_defaults(handler=_command_sweep, on_interrupt=kept)

    render = commands.add_parser(
        "render", help="render a scene with the PSF method (Algorithms 1-2), optionally beside volpath"
    )
    add_render_arguments(render)
    references_kept = "finished volpath references are kept in their cache"
    render.set_defaults(handler=_command_render, on_interrupt=references_kept)

    report = commands.add_parser(
        "render-report", help="every scene beside volpath: errors, times, what each shortcut saves (HTML)"
    )
    add_render_report_arguments(report)
    report.set_defaults(handler=_command_render_report, on_interrupt=references_kept)
    return parser


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    """A warning as ``mspsf: warning: ...`` on a line of its own (no file name, no source line)."""
    return f"mspsf: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mspsf`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    shown_as, warnings.formatwarning = warnings.formatwarning, _one_line_warning
    try:
        status = int(args.handler(args))
        sys.stdout.flush()  # inside the try: a reader gone away is seen here, not at exit
        return status
    except BackendUnavailable as error:
        print(f"mspsf: {error}", file=sys.stderr)
        return 3
    except ValueError as error:
        print(f"mspsf: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of our output went away (`mspsf model | head -1`): as `yes | head`
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 128 + signal.SIGPIPE
    except OSError as error:  # a file system failure during the work (a full disk, a vanished folder)
        print(f"mspsf: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"mspsf: interrupted; {args.on_interrupt}", file=sys.stderr)
        return 130
    finally:
        warnings.formatwarning = shown_as


if __name__ == "__main__":
    sys.exit(main())
