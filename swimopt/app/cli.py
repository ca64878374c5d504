"""The ``swimopt`` command line: list, run, reproduce, report, identify."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..errors import SwimoptError

DEFAULT_RUNS = Path("runs")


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
    from .reports.writer import run_problem

    problem = load_problem(args.file)
    out = Path(args.out) if args.out else DEFAULT_RUNS / problem.name
    output = run_problem(
        problem, out, quick=args.quick, progress=not args.no_progress, resume=args.resume
    )
    print(f"{problem.name}: written to {out}/ (report.md, summary.json, figures)")
    for c in output.comparisons:
        print(
            f"  {c.quantity}: paper {c.paper:.6g}, swimopt {c.swimopt:.6g} "
            f"(rel. error {c.rel_error:.2e})"
        )
    return 0


def _cmd_reproduce(args) -> int:
    from tqdm.auto import tqdm

    from .problems import load_problem, problem_paths
    from .reports.writer import run_problem, write_reproduce_report

    out = Path(args.out)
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
    return 0


def _cmd_report(args) -> int:
    if args.what == "floquet":
        from .problems import load_problem
        from .reports.floquet import write_floquet_report

        problem = load_problem(args.file)
        out = Path(args.out) if args.out else DEFAULT_RUNS / f"{problem.name}_floquet"
        path = write_floquet_report(problem, out, quick=args.quick, progress=not args.no_progress)
        print(f"report: {path}")
        return 0
    raise SystemExit(f"unknown report '{args.what}'")


def _cmd_identify(args) -> int:
    from .reports.identify import write_identify_report

    out = Path(args.out) if args.out else DEFAULT_RUNS / f"identify_{Path(args.data).stem}"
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
    return 0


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


def main(argv: list[str] | None = None) -> int:
    from threadpoolctl import threadpool_limits

    args = build_parser().parse_args(argv)
    try:
        # swimopt's linear algebra is many small products (panel method, MPC, collocation):
        # BLAS threads only cost there, up to 5-10x on a loaded 2-core machine (measured)
        with threadpool_limits(limits=1, user_api="blas"):
            return args.func(args)
    except SwimoptError as exc:
        print(f"swimopt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swimopt: interrupted; finished work is kept (use --resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
