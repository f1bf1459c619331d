"""The ``labkit`` command: parse arguments, call the library, print.

Every subcommand is a thin wrapper. A :class:`labkit.errors.LabkitError` is printed
as ``labkit: error: ...`` on stderr, without a traceback, and the exit code is 2.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from labkit.errors import LabkitError
from labkit.figures import DPI, DPI_RANGE, FORMATS


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, sort_keys=False))


# --------------------------------------------------------------------------- stage 1-2
def _cmd_dfa(args) -> int:
    from labkit.ltl import parse, to_dfa, to_hoa

    exclusive = capacity = None
    if args.scene:
        from labkit.planning import capacity_groups, load_scene

        scene = load_scene(args.scene)
        exclusive, capacity = scene.exclusive_groups(), capacity_groups(scene)
    dfa = to_dfa(parse(args.formula), exclusive=exclusive, capacity=capacity)
    if args.hoa:
        print(to_hoa(dfa), end="")
    elif args.json:
        _print_json(dfa.to_json())
    else:
        print(dfa.describe())
    return 0


# --------------------------------------------------------------------------- stage 3-4
def _cmd_plan(args) -> int:
    from labkit.errors import LabkitError
    from labkit.planning import load_scene, plan_task

    scene = load_scene(args.scene)
    result = plan_task(scene, args.task, method=args.method, cost=args.cost, heuristic=args.heuristic,
                       max_nodes=args.max_nodes, timeout=args.timeout)
    if result.budget:
        raise LabkitError(f"{result.reason} (see --max-nodes, --timeout)")
    if args.json:
        _print_json(result.to_json())
    else:
        print(result.describe())
    return 0 if result.found else 1


# --------------------------------------------------------------------------- stage 7
def _cmd_run(args) -> int:
    from labkit.sim import run_task, write_run
    from labkit.sim.camera import parse_size
    from labkit.sim.files import gif_frame_every, video_frame_every, video_path

    size = parse_size(args.size)  # bad --size or --video: an error before the run, not after it
    video = video_path(args.video) if args.video else None
    every = video_frame_every() if video else gif_frame_every() if args.gif else 0
    run = run_task(args.scene, args.task, displace=args.displace, frame_every=every, frame_size=size,
                   progress=not args.json and None, max_nodes=args.max_nodes, timeout=args.timeout,
                   moves=args.move or ())
    write_run(run, Path(args.out), gif=args.gif, video=video, frame_every=every)
    report = run.report
    if args.json:
        _print_json(report)
    else:
        print(f"success: {report['success']}  (trace accepted: {report['trace_accepted']}, "
              f"final arrangement as planned: {report['arrangement_matches']})")
        for reason in report["failure_reasons"]:
            print(f"failed: {reason}")
        clearance = report["min_clearance_m"]
        at = f" ({report['min_clearance_at']})" if report["min_clearance_at"] else ""
        print(f"min clearance: {'-' if clearance is None else f'{clearance:.4f} m'}{at}; deepest penetration "
              f"{report['max_penetration_m'] * 1000:.2f} mm (tolerance {report['grip_tolerance_m'] * 1000:g} mm); "
              f"sim {report['sim_seconds']:.1f} s in {report['wall_seconds']:.1f} s wall")
        by_link = report["min_clearance_by_link_m"]
        if by_link:
            print("clearance by link (m): " + ", ".join(f"{name} {value:.3f}" for name, value in by_link.items()))
        if report["moved_by_hand"]:
            print(f"moved by hand: {', '.join(report['moved_by_hand'])} (judged by the task's trace)")
        for event in report["events"]:
            by = f" ({event['by']})" if event["by"] else ""
            print(f"event at {event['time']:.2f} s: {event['object']} moved from {event['from'] or 'no region'} "
                  f"to {event['to'] or 'no region'}{by}")
        for replan in report["replans"]:
            found = f"{replan['plan_length']} actions" if replan["found"] else f"no plan: {replan['reason']}"
            print(f"replanned at {replan['time']:.2f} s from DFA state {replan['dfa_state']}: {found} "
                  f"({replan['planning_seconds'] * 1000:.1f} ms)")
        for path in report.get("files", []):
            print(f"wrote {path}")
    return 0 if report["success"] else 1


# --------------------------------------------------------------------------- figures, bench
def _cmd_render(args) -> int:
    from labkit.figures import listing, render

    if args.list:
        rows = listing()
        if args.json:
            _print_json([{"name": n, "notebook": nb, "caption": c} for n, nb, c in rows])
        else:
            width = max(len(n) for n, _, _ in rows)
            for name, notebook, caption in rows:
                print(f"{name:<{width}}  {notebook:<26}  {caption}")
        return 0
    if not args.out:
        raise LabkitError("render: --out DIR is required (or --list)")
    paths = render(args.out, names=args.names, format=args.format, dpi=args.dpi,
                   progress=False if args.json else None)
    if args.json:
        _print_json([str(p) for p in paths])
    else:
        for p in paths:
            print(f"wrote {p}")
    return 0


def _cmd_book(args) -> int:
    from labkit.book import build

    book = build(args.out, notebooks=args.notebooks, student=args.student, progress=False if args.json else None)
    if args.json:
        _print_json({"index": str(book.index), "pages": [str(p) for p in book.pages],
                     "figures": [str(p) for p in book.rendered], "seconds": book.seconds})
    else:
        for page in book.pages:
            print(f"wrote {page}  ({book.seconds[page.stem]:.1f} s)")
        print(f"wrote {book.index}: {len(book.pages)} pages, {len(book.rendered)} figures rendered apart, "
              f"{book.seconds['total']:.1f} s; open it in a browser, no server needed")
    return 0


def _cmd_bench(args) -> int:
    from labkit.bench import run, table

    rows = run(names=args.names, quick=args.quick, progress=False if args.json else None)
    if args.json:
        _print_json(rows)
    else:
        print(table(rows))
    return 0


#: The demo's task: Task 2 as the English says it (``labkit.paper.PHI2_TIGHTENED``), and why.
DEMO_TASK = "task2_tightened"
DEMO_WHY = ("Task 2 as its English says (task2_tightened): eq. (8) as written lets the shortest plan serve "
            "the meat before heating it (notebook 04), the tightened formula heats it first")


def _cmd_demo(args) -> int:
    """The README's main job: every course figure, then Task 2 (tightened) executed with its GIF."""
    out = Path(args.out)
    _cmd_render(argparse.Namespace(out=out / "figures", names=None, format="png", dpi=DPI, list=False, json=False))
    print(f"demo: {DEMO_WHY}")
    code = _cmd_run(argparse.Namespace(scene=None, task=DEMO_TASK, out=out / "task2", gif=True, video=None, size="320x240",
                                       displace=None, move=None, json=False, max_nodes=MAX_NODES, timeout=TIMEOUT))
    print(f"demo: course figures in {out / 'figures'}/, Task 2 animation {out / 'task2' / 'run.gif'}, "
          f"plots {out / 'task2' / 'ee_path.png'} and {out / 'task2' / 'clearance.png'}, "
          f"every control step in {out / 'task2' / 'trajectory.npz'}")
    return code


# --------------------------------------------------------------------------- grading
def _cmd_release(args) -> int:
    from labkit.grading import release

    for path in release(Path(args.src), Path(args.out)):
        print(f"wrote {path}")
    return 0


def _cmd_grade(args) -> int:
    from labkit.grading import grade

    summary = grade(Path(args.submissions), Path(args.out), jobs=args.jobs,
                    progress=False if args.json else None,
                    on_warning=lambda text: print(f"labkit: warning: {text}", file=sys.stderr, flush=True))
    if args.json:
        _print_json(summary)
    else:
        for student, total, maximum in summary["totals"]:
            print(f"{student:<24} {total:>6g} / {maximum:g}")
        print(f"wrote {Path(args.out) / 'grades.csv'} and students/<student>/feedback.md, results.json "
              f"({summary['seconds']:.1f} s)")
    return 0


def _cmd_student_edition(args) -> int:
    from labkit.grading.edition import student_edition

    summary = student_edition(Path(args.out), args.notebooks)
    if args.json:
        _print_json(summary)
    else:
        print(f"wrote the student edition in {summary['out']}: {len(summary['notebooks'])} released notebooks, "
              f"labkit, environment.txt, README.md ({summary['files']} files; {summary['scanned']} scanned for "
              f"{summary['answers']} answer texts: none found)")
    return 0


def _cmd_gradescope(args) -> int:
    from labkit.grading.gradescope import bundle

    summary = bundle(Path(args.out), args.checks)
    if args.json:
        _print_json(summary)
    else:
        print(f"wrote {summary['out']} ({summary['bytes'] / 1e6:.1f} MB, {summary['files']} files): setup.sh, "
              f"run_autograder, labkit, environment.txt and the hidden checks {', '.join(summary['checks'])}; "
              f"upload it as the assignment's autograder")
    return 0


def _cmd_course(args) -> int:
    from labkit.grading.course import check_course
    from labkit.resources import course_dir

    notebooks, checks = course_dir("notebooks", args.notebooks), course_dir("checks", args.checks)
    problems = check_course(notebooks, checks)
    for problem in problems:
        print(problem)
    if problems:
        print(f"labkit: {len(problems)} problem(s) in the course {notebooks} (hidden checks {checks})", file=sys.stderr)
        return 1
    print(f"course ok: {notebooks} against the hidden checks in {checks}")
    return 0


MAX_NODES, TIMEOUT = 1_000_000, 60.0
"""Default search budgets of ``labkit plan`` and ``labkit run``: product nodes (≈ 0.4 GB on
the fly, refused before building by the explicit method when its bound is larger), seconds."""


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            value = None
        if value is None or not value > 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value
    return parse


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand (choices come from the library's constants)."""
    from labkit.planning.plan import HEURISTICS, METHODS
    from labkit.planning.product import COSTS

    def budget_options(s):
        s.add_argument("--max-nodes", type=_positive(int), default=MAX_NODES,
                       help=f"product node budget of the search (default {MAX_NODES})")
        s.add_argument("--timeout", type=_positive(float), default=TIMEOUT,
                       help=f"time budget of the search in s (default {TIMEOUT:g})")

    p = argparse.ArgumentParser(prog="labkit", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("dfa", help="build the minimal DFA of a co-safe LTL formula")
    s.add_argument("formula")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true")
    g.add_argument("--hoa", action="store_true", help="print HOA v1")
    s.add_argument("--scene", help="build over the physically possible alphabet of this scene")
    s.set_defaults(fn=_cmd_dfa)

    s = sub.add_parser("plan", help="plan a task in a scene (product graph search)")
    s.add_argument("--scene", help="scene file (default: the paper's assistive scene)")
    s.add_argument("--task", required=True, help="a task name of the scene or a formula")
    s.add_argument("--method", choices=METHODS, default=METHODS[0],
                   help="search on the fly, or build the explicit product and run Dijkstra (the paper)")
    s.add_argument("--cost", choices=COSTS, default=COSTS[0], help="number of actions, or end-effector travel (m)")
    s.add_argument("--heuristic", choices=HEURISTICS, default=HEURISTICS[0],
                   help="A* heuristic for --method onthefly: relaxed-DFA distance, DFA distance, none (Dijkstra)")
    budget_options(s)
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_plan)

    s = sub.add_parser("run", help="plan and execute a task on the simulated JACO")
    s.add_argument("--scene")
    s.add_argument("--task", required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--gif", action="store_true", help="also write an animated GIF and plots")
    s.add_argument("--video", metavar="FILE.mp4",
                   help="also write an H.264 video in simulated time (a frame every 10 control steps: 10 fps)")
    s.add_argument("--size", default="320x240", metavar="WxH",
                   help="frame size in pixels for --gif and --video, up to 1280x960 (default 320x240)")
    s.add_argument("--displace", help="OBJECT:DX,DY@STEP, move an object mid-run (m, control step)")
    s.add_argument("--move", action="append", metavar="OBJECT:LOCATION@STEP",
                   help="put an object into another location at a control step, as a person would; the robot "
                        "notices and replans (several allowed)")
    budget_options(s)
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_run)

    s = sub.add_parser("render", help="write the course figures as PNG, SVG or PDF, headless")
    s.add_argument("--out", help="output folder (required unless --list)")
    s.add_argument("names", nargs="*", help="figure names (default: all)")
    s.add_argument("--format", choices=FORMATS, default="png",
                   help="png (raster), svg (text kept as text) or pdf (TrueType fonts embedded)")
    s.add_argument("--dpi", type=int, default=DPI, help=f"dots per inch, {DPI_RANGE[0]}-{DPI_RANGE[1]} (default {DPI})")
    s.add_argument("--list", action="store_true", help="print each figure's name, notebook and caption")
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_render)

    s = sub.add_parser("book", help="execute the course notebooks and write them as a static web site")
    s.add_argument("--out", required=True, help="the site's folder (index.html and one page per notebook)")
    s.add_argument("--student", action="store_true", help="the released notebooks instead of the instructor ones")
    s.add_argument("--notebooks", help="folder of the course notebooks (default: ./notebooks, then labkit's checkout)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_book)

    s = sub.add_parser("bench", help="run the benchmark table")
    s.add_argument("names", nargs="*", help="benchmark names (default: all)")
    s.add_argument("--json", action="store_true")
    s.add_argument("--quick", action="store_true", help="fewer repetitions")
    s.set_defaults(fn=_cmd_bench)

    s = sub.add_parser("demo", help="the main job: render the figures and run Task 2 (tightened) with its GIF")
    s.add_argument("--out", default="out")
    s.set_defaults(fn=_cmd_demo)

    s = sub.add_parser("release", help="write the student versions of the course notebooks")
    s.add_argument("src")
    s.add_argument("--out", required=True)
    s.set_defaults(fn=_cmd_release)

    s = sub.add_parser("student-edition", help="write the folder students get: released notebooks, labkit, "
                                              "environment.txt, README (no answers)")
    s.add_argument("--out", required=True, help="a new or empty folder")
    s.add_argument("--notebooks", help="the instructor notebooks (default: ./notebooks, then the checkout's)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_student_edition)

    s = sub.add_parser("gradescope", help="write the Gradescope autograder bundle (setup.sh, run_autograder, "
                                         "labkit, the hidden checks)")
    s.add_argument("--out", required=True, help="the .zip to write, e.g. autograder.zip")
    s.add_argument("--checks", help="the hidden checks (default: $LABKIT_CHECKS, ./tests/checks, the checkout's)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_gradescope)

    s = sub.add_parser("course", help="check the course after an edit: notebooks against the hidden checks")
    s.add_argument("action", choices=["check"])
    s.add_argument("--notebooks", help="the instructor notebooks (default: ./notebooks, then the checkout's)")
    s.add_argument("--checks", help="the hidden checks (default: $LABKIT_CHECKS, ./tests/checks, the checkout's)")
    s.set_defaults(fn=_cmd_course)

    s = sub.add_parser("grade", help="grade a folder of submissions (one folder per student)")
    s.add_argument("submissions")
    s.add_argument("--out", required=True)
    s.add_argument("--jobs", type=int, default=1)
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=_cmd_grade)
    return p


def main(argv=None) -> int:
    """Entry point of the ``labkit`` console script."""
    import matplotlib

    matplotlib.use("Agg")  # the command line is headless: figures go to files, never to windows
    args = build_parser().parse_args(argv)
    try:
        return args.fn(args)
    except LabkitError as exc:
        print(f"labkit: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("labkit: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print("labkit: error: out of memory", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `labkit dfa ... | head`: the reader left, nothing to report
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
