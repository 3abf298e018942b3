"""The ``grainstress`` command line: a thin layer over the Python API."""
from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import List, Optional

import typer

from grainstress.io.hdf5 import ResultsFileError
from grainstress.scene import SceneError, builtin_scene_text, builtin_scenes, load_scene

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Stress propagation and force fluctuations in granular packings.")


def _version(value: bool):
    if value:
        from grainstress.version import __version__, git_revision

        typer.echo(f"grainstress {__version__} (git {git_revision()})")
        raise typer.Exit()


@app.callback()
def _options(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                          help="print the version and git revision, and exit"),
             verbose: bool = typer.Option(False, "-v", "--verbose",
                                          help="also log INFO messages: grainstress's (batch sizes) and Dask's "
                                               "(cluster start and stop, workers)")):
    """Stress propagation and force fluctuations in granular packings."""
    _log_levels(verbose)


def _log_levels(verbose: bool) -> None:
    """WARNING and above on stderr, INFO too with --verbose; Dask's scheduler and nanny log INFO lines through
    the same handler (distributed keeps its loggers at INFO and propagates to ours), so the level is the
    handler's, not a logger's."""
    level = logging.INFO if verbose else logging.WARNING
    for handler in logging.getLogger().handlers:
        handler.setLevel(level)
    logging.getLogger("grainstress").setLevel(level)


def _fail(msg: str, code: int = 2):
    typer.echo(msg, err=True)
    raise typer.Exit(code)


def _overrides(items: List[str]) -> dict:
    """``key=value`` pairs; values are read as TOML (numbers, strings, booleans, lists)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    from grainstress.scene.parsing import exact_float
    out = {}
    for item in items:
        if "=" not in item:
            _fail(f"--set: expected key=value, got {item!r}")
        key, value = item.split("=", 1)
        try:
            out[key.strip()] = tomllib.loads(f"v = {value}", parse_float=exact_float)["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = value
        except RecursionError:
            _fail(f"--set {key.strip()}: the value is nested too deeply")
    return out


def _figure_path(path: Path) -> Path:
    """``path`` if a figure may be written there: never over a results file (a name ending in .h5, or
    any file that holds HDF5)."""
    import h5py

    if path.suffix.lower() in (".h5", ".hdf5", ".nc") or (path.is_file() and h5py.is_hdf5(path)):
        _fail(f"-o/--out: {path} is a results file name or holds HDF5; a figure is never written over it "
              f"(give a .png, .pdf or .svg path)")
    return path


def _save(save, *args) -> Optional[Path]:
    """Write a figure, or fail with one line (an unwritable folder, a format matplotlib does not know)."""
    try:
        return save(*args)
    except (OSError, ValueError) as err:
        _fail(f"error: cannot write the figure {args[1]}: {getattr(err, 'strerror', None) or err}", 1)


@app.command()
def run(scene: Optional[str] = typer.Argument(None, help="scene TOML file or built-in name (default: 'default')"),
        out: Optional[Path] = typer.Option(None, "-o", "--out", help="results file (default: NAME.h5)"),
        resume: bool = typer.Option(False, "--resume", help="continue an interrupted run in OUT"),
        overwrite: bool = typer.Option(False, "--overwrite", help="replace an existing OUT"),
        set_: List[str] = typer.Option([], "--set", help="override a scene key, e.g. --set ensemble.realisations=100"),
        quiet: bool = typer.Option(False, "-q", "--quiet", help="no progress bar, no summary"),
        figure: bool = typer.Option(True, "--figure/--no-figure",
                                    help="write OUT.png beside the results (later: grainstress plot OUT.h5)"),
        workers: Optional[int] = typer.Option(None, "--workers", min=1, help="Dask LocalCluster of N processes (loopback)"),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help="join a Dask scheduler, e.g. tls://host:8786"),
        gpus: bool = typer.Option(False, "--gpus", help="dask-cuda LocalCUDACluster, one worker per GPU"),
        tls_ca: Optional[Path] = typer.Option(None, "--tls-ca-file", help="CA certificate for a TLS scheduler"),
        tls_cert: Optional[Path] = typer.Option(None, "--tls-cert", help="client certificate (PEM)"),
        tls_key: Optional[Path] = typer.Option(None, "--tls-key", help="client private key (PEM)"),
        dashboard: bool = typer.Option(False, "--dashboard", help="serve the Dask dashboard of the cluster "
                                       "--workers/--gpus start, on 127.0.0.1:8787")):
    """Run a scene and write OUT.h5 and OUT.png, the figure that fits it (a pile's pressure profile, P(w/<w>), ...).

    The figure is a fixed cost of a few tenths of a second, whatever the ensemble; ``--no-figure`` leaves it
    to a later ``grainstress plot OUT.h5`` (scripted or short GPU runs, where it is most of the wall time)."""
    from grainstress.plot import save as save_figure
    from grainstress.runners.ensemble import run as run_scene

    try:
        sc = load_scene(scene)
        if set_:
            sc = sc.replace(**_overrides(set_))
    except SceneError as err:
        _fail(str(err))
    out = out or Path(f"{sc.name}.h5")
    if out.suffix != ".h5" or out.is_dir():
        _fail(f"-o/--out: must be a file name ending in .h5 (the results file; the figure goes beside it as "
              f".png), got {str(out)!r}")
    try:
        security = None
        if tls_ca or tls_cert or tls_key:
            from distributed.security import Security
            security = Security(tls_ca_file=str(tls_ca) if tls_ca else None,
                                tls_client_cert=str(tls_cert) if tls_cert else None,
                                tls_client_key=str(tls_key) if tls_key else None, require_encryption=True)
        res = run_scene(sc, out, resume=resume, overwrite=overwrite, progress=None if not quiet else False,
                        workers=workers, scheduler=scheduler, gpus=gpus, security=security, dashboard=dashboard,
                        quiet=quiet)
    except (FileExistsError, ResultsFileError, ValueError, RuntimeError, OSError, MemoryError) as err:
        _fail(f"error: {err}")
    except KeyboardInterrupt:
        _fail(f"interrupted; completed batches are in {out} (continue with --resume)", 130)
    png = _save(save_figure, res, _figure_path(out.with_suffix(".png"))) if figure else None
    if not quiet:
        typer.echo(res.provenance["run_summary"])
        typer.echo(f"wrote {out}" + (f" and {png}" if png else ""))


def _tls_security(tls_ca: Optional[Path], tls_cert: Optional[Path], tls_key: Optional[Path]):
    """A Dask Security requiring encryption when any certificate is given, else None."""
    if not (tls_ca or tls_cert or tls_key):
        return None
    from distributed.security import Security
    return Security(tls_ca_file=str(tls_ca) if tls_ca else None, tls_client_cert=str(tls_cert) if tls_cert else None,
                    tls_client_key=str(tls_key) if tls_key else None, require_encryption=True)


@app.command()
def sweep(scene: str = typer.Argument(..., help="scene TOML file or built-in name"),
          # "\\[" : a literal "[" in rich markup, which typer renders the help with
          vary: List[str] = typer.Option(..., "--vary", help="KEY=START:STOP:N or KEY=\\[a, b, ...]; repeat for a grid, "
                                         "e.g. --vary model.p.p_max=0.1:1.0:10"),
          out: Optional[Path] = typer.Option(None, "-o", "--out", help="sweep file (default: NAME.sweep.h5)"),
          resume: bool = typer.Option(False, "--resume", help="continue an interrupted sweep in OUT"),
          overwrite: bool = typer.Option(False, "--overwrite", help="replace an existing OUT"),
          set_: List[str] = typer.Option([], "--set", help="override a scene key for every point"),
          quiet: bool = typer.Option(False, "-q", "--quiet", help="no progress, no summary"),
          workers: Optional[int] = typer.Option(None, "--workers", min=1, help="Dask LocalCluster of N processes (loopback)"),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="join a Dask scheduler, e.g. tls://host:8786"),
          gpus: bool = typer.Option(False, "--gpus", help="dask-cuda LocalCUDACluster, one worker per GPU"),
          tls_ca: Optional[Path] = typer.Option(None, "--tls-ca-file", help="CA certificate for a TLS scheduler"),
          tls_cert: Optional[Path] = typer.Option(None, "--tls-cert", help="client certificate (PEM)"),
          tls_key: Optional[Path] = typer.Option(None, "--tls-key", help="client private key (PEM)")):
    """Run a scene over the grid of the --vary axes and write one file with the swept keys as dimensions."""
    from grainstress.runners.sweep import SweepError
    from grainstress.runners.sweep import sweep as run_sweep
    from grainstress.runners.sweep_grid import make_axes, parse_vary

    try:
        sc = load_scene(scene)
        if set_:
            sc = sc.replace(**_overrides(set_))
        axes = make_axes([parse_vary(v) for v in vary])
    except SceneError as err:
        _fail(str(err))
    except SweepError as err:
        _fail(f"error: {err}")
    out = out or Path(f"{sc.name}.sweep.h5")

    def tell(i, n, where):
        if not quiet:
            typer.echo(f"point {i + 1}/{n}: " + ", ".join(f"{k}={v}" for k, v in where.items()), err=True)

    try:
        ds = run_sweep(sc, axes, out, resume=resume, overwrite=overwrite, progress=None if not quiet else False,
                       on_point=tell, workers=workers, scheduler=scheduler, gpus=gpus,
                       security=_tls_security(tls_ca, tls_cert, tls_key))
    except (FileExistsError, ResultsFileError, SweepError, ValueError, RuntimeError, OSError) as err:
        _fail(f"error: {err}")
    except KeyboardInterrupt:
        _fail(f"interrupted; finished points are in {out} (continue with --resume)", 130)
    if not quiet:
        typer.echo(f"wrote {out}: {ds.attrs['points']} points over " + " x ".join(
            f"{k} ({ds.sizes[k]})" for k in ds.attrs["sweep_keys"]))


@app.command()
def validate(scene: str = typer.Argument(..., help="scene TOML file or built-in name")):
    """Print the resolved scene and the effects compiled into its kernels, or its errors."""
    from grainstress.models.registry import plan_from_scene

    try:
        sc = load_scene(scene)
    except SceneError as err:
        _fail(str(err))
    typer.echo(sc.to_toml())
    typer.echo("# effects compiled in:")
    for e in plan_from_scene(sc).effects():
        typer.echo(f"#   {e}")


@app.command()
def scenes():
    """List the built-in scenes, one line each."""
    for name, desc in builtin_scenes().items():
        typer.echo(f"{name:24s} {desc}")


@app.command()
def show(name: str = typer.Argument(..., help="built-in scene name (see 'grainstress scenes')")):
    """Print a built-in scene's TOML, to copy and edit: grainstress show green > my.toml."""
    try:
        typer.echo(builtin_scene_text(name), nl=False)
    except SceneError as err:
        _fail(str(err))


@app.command()
def plot(results: Path = typer.Argument(..., help="results file written by 'grainstress run'"),
         out: Optional[Path] = typer.Option(None, "-o", "--out", help="PNG path (default: beside the file)"),
         what: Optional[str] = typer.Option(None, "--what", help="histogram | response | profile | pressure | "
                                            "correlation (default: the one that fits the scene)")):
    """Plot an observable of a results file (default: the figure that fits its scene)."""
    from grainstress.plot import check_what, default_what
    from grainstress.plot import save as save_figure
    from grainstress.runners.ensemble import open_results

    try:
        res = open_results(results)
    except ResultsFileError as err:
        _fail(f"error: {err}")
    what = what or default_what(res)
    if what is None:
        _fail(f"{results}: nothing to plot (the scene observes none of histogram, response, profile, pressure, "
              "correlation)")
    try:
        check_what(res, what)
    except ValueError as err:
        _fail(f"{results}: {err}")
    png = _save(save_figure, res, _figure_path(out or results.with_suffix(".png")), what)
    typer.echo(f"wrote {png}")


@app.command()
def compare(results: Path = typer.Argument(..., help="results file written by 'grainstress run'"),
            out: Optional[Path] = typer.Option(None, "-o", "--out", help="figure path (default: NAME.compare.png)"),
            check: bool = typer.Option(False, "--check", help="exit 1 if a comparison fails or none is checked")):
    """Overlay simulation and theory wherever the scene matches a known result: residuals in units of
    the error from the spread between realisations, and a pass/fail verdict per comparison."""
    from grainstress import compare as cmp
    from grainstress.compare import comparisons, plot_comparisons
    from grainstress.runners.ensemble import open_results

    try:
        res = open_results(results)
    except ResultsFileError as err:
        _fail(f"error: {err}")
    comps = comparisons(res)
    if not comps:
        _fail(f"{results}: no theory matches this scene (model {res.scene.model.kind})", 1)
    typer.echo(cmp.TOLERANCE)
    for c in comps:
        typer.echo(c.summary())
    png = _save(lambda c, p: plot_comparisons(c, p, title=f"{res.scene.name}: {res.completed} realisations"),
                comps, _figure_path(out or results.with_suffix(".compare.png")))
    typer.echo(f"wrote {png}")
    typer.echo(cmp.tally(comps))
    if check and not cmp.check(comps):
        raise typer.Exit(1)


@app.command()
def verify(results: Path = typer.Argument(..., help="results file written by 'grainstress run'")):
    """Check a results file's checksums and invariants (what --resume, plot and compare check); exit 1 if
    any fails, naming it."""
    from grainstress.io.verify import verify as verify_file
    from grainstress.models.registry import plan_from_scene

    try:
        typer.echo(verify_file(results, plan_from_scene).summary())
    except ResultsFileError as err:
        _fail(f"FAILED: {err}", 1)


@app.command()
def report(out_dir: Path = typer.Argument(Path("report"), help="folder for the PNGs and report.md"),
           full: bool = typer.Option(False, "--full", help="full size (for the GPU machine)"),
           only: List[str] = typer.Option([], "--only", help="just these figures")):
    """Regenerate the paper's figures from built-in scenes, each beside its theory curve."""
    from grainstress.report import build_report

    figs = build_report(out_dir, "full" if full else "ci", only or None)
    for f in figs:
        typer.echo(f"{f.name:10s} {f.path}{'' if f.simulated else '  (theory only)'}")
    typer.echo(f"wrote {out_dir / 'report.md'}")


def main():
    logging.basicConfig(level=logging.WARNING, format="grainstress: %(message)s")
    app()
