"""The ``swimopt`` command line: list, run, reproduce, report, sweep, identify.

Exit codes: 0 success; 2 a user error (bad input: one line under 300 characters that names
the file and key, or the parameter); 1 an internal error (a bug: one line with a pointer to
report it, the traceback in a log file); 3 finished, but a result is worse than its stated
tolerance (an accuracy warning: one line each on stderr, listed in the run's summary under
``accuracy_warnings``; see docs/reliability.md); 4 a sweep finished with failed or missing
points (the store records each point's error); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path

from ..errors import InvalidParameterError, SwimoptError
from .accuracy import ACCURACY_KEY, capture_accuracy_warnings
from .io import write_text

DEFAULT_RUNS = Path("runs")
#: the longest error line the command prints
MAX_ERROR_LINE = 299
#: the exit code of a run that finished with accuracy warnings
EXIT_ACCURACY = 3
#: the exit code of a sweep that finished with failed or missing points
EXIT_INCOMPLETE = 4


def _accuracy_exit(summaries) -> int:
    """Print each accuracy warning of the runs' summaries on stderr (one line each);
    :data:`EXIT_INCOMPLETE` if a summary is a sweep's with failed or missing points
    (``swimopt run`` of a sweep file as well as ``swimopt sweep``), else
    :data:`EXIT_ACCURACY` if there was any warning, else 0."""
    found = [(name, text) for name, s in summaries for text in s.get(ACCURACY_KEY, [])]
    for name, text in found:
        print(_one_line(f"swimopt: accuracy warning: {name}: {text}"), file=sys.stderr)
    incomplete = [(name, s["sweep"]) for name, s in summaries if _incomplete(s)]
    for name, st in incomplete:
        print(
            _one_line(
                f"swimopt: sweep {name}: {st['n_failed']} failed and "
                f"{st['n_missing']} missing of {st['n_points']} points; see its "
                "report.md, rerun with --resume --retry-failed"
            ),
            file=sys.stderr,
        )
    if incomplete:
        return EXIT_INCOMPLETE
    return EXIT_ACCURACY if found else 0


def _incomplete(summary) -> bool:
    """Whether ``summary`` is a sweep's with failed or missing points."""
    st = summary.get("sweep")
    return isinstance(st, dict) and bool(st.get("n_failed") or st.get("n_missing"))


def _out_dir(path: str | Path) -> Path:
    """An output folder: it may exist as a folder, never as a file."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InvalidParameterError("--out", str(out), "a folder (this is an existing file)")
    return out


def _cmd_list(args) -> int:
    from .problems import load_problem, problem_paths

    for path in problem_paths(args.dir):
        try:
            p = load_problem(path)
            flag = "reproduce" if p.reproduce else ""
            print(f"{p.name:28s} {p.kind:16s} {flag:10s} {p.description}")
        except SwimoptError as exc:
            print(f"{path.stem:28s} (not loadable: {exc})")
    return 0


def _cmd_run(args) -> int:
    from .problems import load_problem
    from .run import run_problem

    problem = load_problem(args.file)
    out = _out_dir(args.out if args.out else DEFAULT_RUNS / problem.name)
    output = run_problem(
        problem, out, quick=args.quick, progress=not args.no_progress, resume=args.resume
    )
    print(f"{problem.name}: {out}/ holds {', '.join([*output.files, 'result.json'])}")
    for c in output.comparisons:
        print(
            f"  {c.quantity}: paper {c.paper:.6g}, swimopt {c.swimopt:.6g} "
            f"(rel. error {c.rel_error:.2e})"
        )
    return _accuracy_exit([(problem.name, output.summary)])


def _cmd_reproduce(args) -> int:
    from tqdm.auto import tqdm

    from .problems import load_problem, problem_paths
    from .reports.writer import write_reproduce_report
    from .run import run_problem

    out = _out_dir(args.out)
    problems = [p for p in (load_problem(path) for path in problem_paths()) if p.reproduce]
    start = time.perf_counter()
    results = []
    bar = tqdm(problems, desc="reproduce", unit="problem", disable=args.no_progress)
    for problem in bar:
        bar.set_postfix_str(problem.name)
        output = run_problem(
            problem, out / problem.name, quick=not args.full, progress=False, resume=not args.fresh
        )
        results.append((problem, output))
    report = write_reproduce_report(results, out, wall_time_s=time.perf_counter() - start)
    print(f"report: {report}")
    for problem, output in results:
        for c in output.comparisons:
            print(
                f"  {problem.name:22s} {c.quantity:40s} paper {c.paper:<10.6g} "
                f"swimopt {c.swimopt:<12.6g} rel. error {c.rel_error:.2e}"
            )
    return _accuracy_exit([(problem.name, output.summary) for problem, output in results])


def _cmd_report(args) -> int:
    if args.what == "floquet":
        from .problems import load_problem
        from .reports.floquet import write_floquet_report

        problem = load_problem(args.file)
        out = _out_dir(args.out if args.out else DEFAULT_RUNS / f"{problem.name}_floquet")
        with capture_accuracy_warnings() as accuracy:
            path = write_floquet_report(
                problem, out, quick=args.quick, progress=not args.no_progress
            )
        print(f"report: {path}")
        return _accuracy_exit([(problem.name, {ACCURACY_KEY: accuracy})])
    raise SystemExit(f"unknown report '{args.what}'")


def _cmd_identify(args) -> int:
    from .reports.identify import write_identify_report
    from .reports.writer import SUMMARY_FILE

    out = _out_dir(args.out if args.out else DEFAULT_RUNS / f"identify_{Path(args.data).stem}")
    options = {
        k: v
        for k, v in (
            ("periods", args.periods),
            ("window_time", args.window_time),
            ("drift_tol", args.drift_tol),
        )
        if v is not None
    }
    path = write_identify_report(
        args.data, args.A, args.Omega, out, harmonics=args.harmonics, **options
    )
    print(f"report: {path}")
    summary = json.loads((out / SUMMARY_FILE).read_text(encoding="utf-8"))
    return _accuracy_exit([(Path(args.data).name, summary)])


def _cmd_sweep(args) -> int:
    from .sweeps import load_sweep, run_sweep, sweep_output

    spec = load_sweep(args.file, quick=args.quick)
    out = Path(args.out) if args.out else DEFAULT_RUNS / spec.name
    result = run_sweep(
        spec,
        out,
        scheduler=args.scheduler,
        n_workers=args.workers,
        resume=args.resume,
        retry_failed=args.retry_failed,
        progress=not args.no_progress,
    )
    output = sweep_output(result, out)
    write_text(out / "report.md", output.markdown)
    s = result.stats
    print(
        f"{spec.name}: {s['n_ok']} ok, {s['n_failed']} failed, {s['n_missing']} missing of "
        f"{s['n_points']} points ({s['computed']} computed, {s['reused']} reused) in "
        f"{s['wall_time_s']:.1f} s; store {out}/ (sweep.nc, report.md)"
    )
    # failed or missing points are not an internal error (exit 4): the store says which
    # points and why
    return _accuracy_exit([(spec.name, output.summary)])


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="swimopt",
        description="Optimal control and identification of swimming robots on limit cycles.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the problems in problems/")
    p.add_argument("--dir", default=None, help="a folder of problem files")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("run", help="run one problem file")
    p.add_argument("file", help="a problem file (.toml) or the name of one in problems/")
    p.add_argument("--out", help="output folder (default runs/<name>)")
    p.add_argument("--quick", action="store_true", help="the short version")
    p.add_argument("--resume", action="store_true", help="reuse finished work in the output folder")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("reproduce", help="run every paper problem and write the report")
    p.add_argument("--out", default=str(DEFAULT_RUNS / "reproduce"))
    p.add_argument("--full", action="store_true", help="full-length runs")
    p.add_argument("--fresh", action="store_true", help="recompute finished problems too")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("report", help="write an analysis report")
    p.add_argument("what", choices=["floquet"])
    p.add_argument("file", help="a problem file")
    p.add_argument("--out")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("sweep", help="run a sweep problem file on Dask")
    p.add_argument("file", help="a problem file of kind sweep")
    p.add_argument(
        "--scheduler", help="address of a running Dask scheduler (default: a local cluster)"
    )
    p.add_argument(
        "--workers", type=int, help="worker processes of the local cluster (default: CPUs)"
    )
    p.add_argument("--resume", action="store_true", help="keep the finished points in --out")
    p.add_argument("--retry-failed", action="store_true", help="with --resume: rerun failed points")
    p.add_argument("--out", help="the store (default runs/<name>)")
    p.add_argument("--quick", action="store_true", help="the quick grid, quick points")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("identify", help="identify a surrogate sleigh from a marker CSV")
    p.add_argument("data", help="CSV: time, front x, front y, rear x, rear y")
    p.add_argument("--A", type=float, required=True, help="torque amplitude")
    p.add_argument("--Omega", type=float, required=True, help="forcing frequency [rad/s]")
    p.add_argument("--harmonics", type=int, default=1, help="harmonics of the fit (default 1)")
    p.add_argument(
        "--periods",
        type=int,
        help="whole periods fitted at the end of the record (default: the second half)",
    )
    p.add_argument(
        "--window-time", type=float, help="Savitzky-Golay window [s] for the derivatives"
    )
    p.add_argument(
        "--drift-tol", type=float, help="accepted drift between consecutive periods (default 0.01)"
    )
    p.add_argument("--out")
    p.set_defaults(func=_cmd_identify)
    return parser


def _one_line(text: str) -> str:
    """``text`` on one line of at most :data:`MAX_ERROR_LINE` characters."""
    line = " ".join(str(text).split())
    return line if len(line) <= MAX_ERROR_LINE else line[: MAX_ERROR_LINE - 3] + "..."


def _internal_error(exc: BaseException) -> int:
    """Exit code 1: one line with a pointer to report the bug; the traceback in a log."""
    fd, log = tempfile.mkstemp(prefix="swimopt-crash-", suffix=".log")
    with os.fdopen(fd, "w") as fh:
        fh.write(f"swimopt {' '.join(sys.argv[1:])}\n\n")
        traceback.print_exception(exc, file=fh)
    head = _one_line(f"swimopt: internal error ({type(exc).__name__}: {exc})")
    print(head, file=sys.stderr)
    print(
        f"this is a bug in swimopt: please report it to its maintainers (issue tracker of the "
        f"swimopt repository) with the command line and the traceback in {log}",
        file=sys.stderr,
    )
    return 1


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (0, 1, 2, 3, 4 or 130, see the module)."""
    from threadpoolctl import threadpool_limits

    args = build_parser().parse_args(argv)
    try:
        # swimopt's linear algebra is many small products (panel method, MPC, collocation):
        # BLAS threads only cost there, up to 5-10x on a loaded 2-core machine (measured)
        with threadpool_limits(limits=1, user_api="blas"):
            return args.func(args)
    except SwimoptError as exc:
        print(_one_line(f"swimopt: error: {exc}"), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swimopt: interrupted; finished work is kept (use --resume)", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (`swimopt list | head`): not an error; point
        # stdout at /dev/null so that the interpreter's final flush does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:
        return _internal_error(exc)


if __name__ == "__main__":
    sys.exit(main())
