"""Command line: ``python -m passive_last_joint report|plan ...``.

``report [--json]``
    Run every claim of the paper and print the reproduction table, grouped by the paper's
    section, each claim with what its verdict rests on (``--json``: a list of records).
``plan --start X,Y,THETA_DEG --goal X,Y,THETA_DEG --T 10 --xi XS,XG [--eta ES,EG] [--g0 G] [--K K]
[--csv FILE --rate HZ [--arm L1,L2,L3 --masses M1,M2,M3]]``
    Plan one rest-to-rest transfer; print min |rho| and its time; optionally
    write the sampled plan (and the arm's joint motion and torques) as CSV.

Bad input gets one line on stderr and exit status 2, never a traceback: malformed or
non-finite numbers, a singular plan, and numbers that double precision cannot plan
(:mod:`planning.precision`: the message gives the range of durations that would pass).
Every option is checked before anything is planned or printed (``--arm`` and ``--masses`` need
``--csv``; ``--csv`` and ``--rate`` go together); echoed values are cut to a short prefix.  The CSV
is written whole or not at all (:meth:`planning.Plan.to_csv`); Ctrl-C ends with one line and exit
status 130, and leaves no partial file.

Angles (``THETA_DEG``) are used as given within +-1e6 degrees and refused beyond: a plan
keeps theta continuous from the start's value (the flat output sees theta only modulo 360
degrees), so reducing a larger angle would quietly change the printed and written theta,
and beyond 1e6 degrees a double no longer holds an angle to 1e-10 degrees.
"""

from __future__ import annotations

import argparse
import json
import math
import sys


#: Longest echo of a value in a message (characters of its repr), and of a whole message.
ECHO, MESSAGE = 40, 300


def _short(text):
    """``repr(text)``, cut to :data:`ECHO` characters (with its length) so that a huge argument is not echoed."""
    r = repr(text)
    return r if len(r) <= ECHO else f"{r[:ECHO]}... ({len(text)} characters)"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse prints usage too; keep it short)
        message = " ".join(message.split())
        if len(message) > MESSAGE:
            message = message[:MESSAGE] + "..."
        self.exit(2, f"{self.prog}: error: {message}\n")


def _number(text):
    """argparse type of one number: a short echo of anything else."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {_short(text)}") from None


def _floats(text, n, name):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--{name} must be {n} comma-separated numbers, got {_short(text)}") from None
    if len(values) != n:
        raise ValueError(f"--{name} must be {n} comma-separated numbers, got {_short(text)}")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"--{name} must be finite, got {_short(text)}")
    return values


#: Largest |angle| in degrees the command line takes (module docstring).
MAX_ANGLE_DEG = 1e6


def _angle(value, name):
    if abs(value) > MAX_ANGLE_DEG:
        raise ValueError(f"--{name} THETA_DEG = {value:g} is beyond +-{MAX_ANGLE_DEG:g} degrees: give the angle "
                         f"within +-360 degrees (the plan sees it modulo 360)")
    return math.radians(value)


def _report(args):
    from . import claims

    results = claims.evaluate()
    if args.json:
        print(json.dumps([r.as_dict() for r in results], indent=2, ensure_ascii=False))
        return 0
    width = max(len(r.id) for r in results)
    for _, title, group in claims.by_section(results):
        print(f"\n== {'Section ' if title[0].isdigit() else ''}{title}")
        for r in group:
            own = "; the project's own finding" if r.source != "paper" else ""
            print(f"{r.id.ljust(width)}  {r.verdict}  {r.where}  [rests on: {r.evidence or 'not stated'}{own}]")
            print(f"{'':{width}}  {r.claim}  --  {r.measured}")
    print("\n" + claims.headline_text(results))
    return 0


def _csv_options(args, K):
    """Check ``--csv``, ``--rate``, ``--arm``, ``--masses`` before planning: the arm (or None)."""
    import os

    from .planning import csv_rows

    if args.arm is None and args.masses is not None:
        raise ValueError("--masses goes with --arm (the arm whose torques --csv writes)")
    if args.csv is None and args.arm is not None:
        raise ValueError("--arm goes with --csv FILE --rate HZ (it adds the arm's joints and torques to the CSV)")
    if (args.csv is None) != (args.rate is None):
        raise ValueError("--csv FILE and --rate HZ go together")
    if args.csv is None:
        return None
    csv_rows(args.T, args.rate)
    folder = os.path.dirname(os.path.abspath(args.csv))
    if not os.path.isdir(folder):
        raise ValueError(f"cannot write --csv {_short(args.csv)}: its folder does not exist")
    if os.path.isdir(args.csv):
        raise ValueError(f"cannot write --csv {_short(args.csv)}: it is a folder")
    if args.arm is None:
        return None
    from .robots import Arm3R

    arm = Arm3R(lengths=_floats(args.arm, 3, "arm"), masses=_floats(args.masses or "10,5,1", 3, "masses"),
                g0=args.g0)
    if abs(arm.K - K) > 1e-12 * K:
        raise ValueError(f"--K {K:g} does not match the arm's last link (K = 2 l3 / 3 = {arm.K:g}); "
                         "pass --K or change --arm")
    return arm


def _plan(args):
    from .planning import LinkState, SingularPlanError, plan_transfer

    xs, ys, ths = _floats(args.start, 3, "start")
    xg, yg, thg = _floats(args.goal, 3, "goal")
    xi = _floats(args.xi, 2, "xi")
    eta = _floats(args.eta, 2, "eta")
    K = args.K
    start, goal = LinkState(xs, ys, _angle(ths, "start")), LinkState(xg, yg, _angle(thg, "goal"))
    arm = _csv_options(args, K)
    try:
        plan = plan_transfer(start, goal, args.T, K=K, g0=args.g0, xi=xi, eta=eta)
    except SingularPlanError as exc:
        print(f"singular plan: {exc}", file=sys.stderr)
        return 2
    value, when = plan.min_abs_rho()
    rows = None
    if args.csv is not None:
        try:
            rows = plan.to_csv(args.csv, args.rate, arm=arm)
        except OSError as exc:
            raise ValueError(f"cannot write --csv {_short(args.csv)}: {exc.strerror or exc}") from None
    print(f"planned {args.T:g} s transfer, K = {K:g} m, g0 = {args.g0:g} m/s^2")
    print(f"min |rho| = {value:.6g} m/s^2 at t = {when:.6g} s")
    if rows is not None:
        print(f"wrote {rows} rows to {args.csv}")
    return 0


_VALUED = ("--start", "--goal", "--xi", "--eta", "--T", "--g0", "--K", "--csv", "--rate", "--arm", "--masses")


def _join_values(argv):
    """``--xi -0.1,-0.1`` -> ``--xi=-0.1,-0.1``: argparse would read a negative list as an option."""
    out, it = [], iter(argv)
    for tok in it:
        if tok in _VALUED:
            nxt = next(it, None)
            out.append(tok if nxt is None else f"{tok}={nxt}")
        else:
            out.append(tok)
    return out


def main(argv=None):
    parser = _Parser(prog="python -m passive_last_joint",
                     description="Planning and control of planar robots with a passive last joint "
                                 "(De Luca & Oriolo, IJRR 2002).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    rep = sub.add_parser("report", help="run every claim and print the reproduction table")
    rep.add_argument("--json", action="store_true", help="print a JSON list of claim records")
    pl = sub.add_parser("plan", help="plan a rest-to-rest transfer and print min |rho|")
    pl.add_argument("--start", required=True, help="X,Y,THETA_DEG of the base of the last link at t = 0")
    pl.add_argument("--goal", required=True, help="X,Y,THETA_DEG at t = T")
    pl.add_argument("--T", type=_number, required=True, help="duration [s]")
    pl.add_argument("--xi", required=True, help="XS,XG: compensator xi at start and goal [m/s^2]")
    pl.add_argument("--eta", default="0,0", help="ES,EG: compensator eta at start and goal [m/s^3]")
    pl.add_argument("--g0", type=_number, default=0.0, help="gravity 9.81 cos(psi) [m/s^2] (default 0)")
    pl.add_argument("--K", type=_number, default=2.0 / 3.0, help="distance of the CP [m] (default 2/3)")
    pl.add_argument("--csv", help="write the sampled plan to this CSV file (with --rate)")
    pl.add_argument("--rate", type=_number, help="samples per second for --csv")
    pl.add_argument("--arm", help="L1,L2,L3: also write joint positions, speeds and torques of this 3R arm")
    pl.add_argument("--masses", help="M1,M2,M3 of the arm [kg] (with --arm; default 10,5,1)")
    try:
        args = parser.parse_args(_join_values(sys.argv[1:] if argv is None else list(argv)))
        return _report(args) if args.command == "report" else _plan(args)
    except ValueError as exc:
        message = " ".join(str(exc).split())
        print(f"error: {message[:MESSAGE] + '...' if len(message) > MESSAGE else message}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `report | head`: the reader left, nothing is wrong
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:  # Ctrl-C: one line, the shell's status for SIGINT; the CSV is whole or absent
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
