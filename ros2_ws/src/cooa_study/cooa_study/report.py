"""``ros2 run cooa_study report RESULTS [-o OUT_DIR]``: the paper's tables with statistics over seeds.

RESULTS is a ``results.json`` (what ``reproduce`` commits as ``docs/study/results.json``), a directory
holding one, or a study directory (``reproduce``'s ``REPRODUCE_OUT``, assembled on the fly, so a study
that is still running can be reported). Writes ``OUT_DIR/report.md`` and ``OUT_DIR/figures/*.png``
(default ``OUT_DIR``: ``<RESULTS directory>/report``). The paper's values come from the package's data
file (``--paper-reference`` to use another). The figures show each controller's median run, re-run by
the batch engine from its ``x`` (``--episodes engine``, deterministic), or read from its recording
(``--episodes recording``, through ``manipulator_recording.load_episodes``; slow).

It needs no ROS graph: ROS arguments are stripped. Bad input prints one line naming the file and the
field and exits with status 2.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from manipulator_common.runtime import run_main

from .markdown import write_report
from .paper import load_paper_reference
from .results import StudyInputError, load_study


def build_parser():
    ap = argparse.ArgumentParser(prog="report", description=__doc__.split("\n\n")[0])
    ap.add_argument("results", metavar="RESULTS", help="results.json, a directory holding one, or a study directory")
    ap.add_argument("-o", "--output", metavar="OUT_DIR", default=None,
                    help="directory for report.md and figures/ (default: <RESULTS directory>/report)")
    ap.add_argument("--episodes", choices=("engine", "recording", "none"), default="engine",
                    help="trajectories of the figures: re-run the median runs' x with the batch engine (default), "
                         "read their recordings where readable (slow), or none")
    ap.add_argument("--paper-reference", metavar="YAML", default=None,
                    help="the paper's reference values (default: the packaged data/paper_reference.yaml)")
    return ap


def strip_ros_args(argv, prog):
    try:
        from rclpy.utilities import remove_ros_args

        return remove_ros_args([prog] + list(argv))[1:]
    except ImportError:
        return list(argv)


def main(argv=None) -> int:
    if argv is None:
        argv = strip_ros_args(sys.argv[1:], "report")
    return run_main(lambda _: _main(build_parser().parse_args(argv)), prog="report")


def _main(args) -> int:
    src = Path(args.results)
    out = Path(args.output) if args.output else (src if src.is_dir() else src.parent) / "report"
    try:
        ref = load_paper_reference(args.paper_reference)
        results = load_study(src)
        if not results.runs:
            raise StudyInputError(f"'{src}' holds no finished, evaluated run")
        path = write_report(results, out, ref, episodes=args.episodes, inputs=[src])
    except (StudyInputError, ValueError) as exc:
        print(f"report: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    n = len(list((out / "figures").glob("*.png")))
    print(f"report: wrote {path} and {n} figure(s) in {out / 'figures'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
