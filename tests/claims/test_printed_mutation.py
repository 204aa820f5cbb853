"""The printed forms and case data of paper.py under mutation: every mutant is killed by a claim or reviewed.

``claims.printed_mutation`` mutates the *input* of the evidence (a printed equation, a number of a
case) and runs the claims that read it.  Here: the generator covers every form with every
operator, a mutant is put in place and taken out again, the static readers include what a claim
reads at run time, a planted equivalent mutant is recognised, and every survivor of the run over
the printed forms is one of :data:`REVIEWED` with the reason it survives (no more, no fewer).  The
case data (``all_results("cases")``) are too slow for this suite: their readers are the whole
report's simulations, recomputed without the disk cache.  ``make mutation`` runs them and stores the
run (``benchmarks/printed-mutation-cases.json``); here the stored run must be of the case data of
``paper.py`` as they are now, and each of its survivors one of :data:`REVIEWED_CASES`.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pytest

from passive_last_joint import claims, paper
from passive_last_joint.claims import printed_mutation as pm
from passive_last_joint.claims import printed_mutation_store as store

#: The stored run of the case-data mutants (``make mutation-cases``).
CASES_RECORD = Path(__file__).resolve().parents[2] / "benchmarks" / "printed-mutation-cases.json"

#: Surviving mutants (by ``Mutant.key``), each with the reason no claim can tell it from the paper.
#: Reviewed by hand: a new survivor fails the test until it is killed by a check or listed here.
REVIEWED: dict[str, str] = {}

#: Surviving case-data mutants of the stored run (by ``Mutant.key``), each with the reason it survives.
#: The run of 2026-12-18 had a 20 s wall-clock budget at load 8-15: every survivor was undecided.  Its
#: undecided survivors were resumed with a 20 s CPU budget (``make mutation-cases CASES_ARGS=--resume``,
#: fewest readers left first) until the deadline: 'decided' ones met every reader, with the reason no
#: evidence of the paper can tell them apart (reviewed by field); the rest are still undecided.
REVIEWED_CASES: dict[str, str] = {
    'LENGTHS number: 1.5 -> 1.65':
        'undecided: 26 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (robots-gantry-tracking, engine-step, sec6-swing-two-phase, ...)',
    'LENGTHS number: 1.5 -> 1.65 #2':
        'undecided: 20 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (sec6-swing-two-phase, flat-tracking, opt-inverted, ...)',
    'ZERO_GRAVITY number: 10.0 -> 11.0 #2':
        'undecided: 19 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (engine-step, opt-inverted, fig6-torques, ...)',
    'ZERO_GRAVITY number: 5.0 -> 5.5':
        'undecided: 28 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (robust-noise, robust-saturation, robust-map-zero-g, ...)',
    'ZERO_GRAVITY number: 1.0 -> 1.1':
        'undecided: 18 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (opt-inverted, fig6-torques, global-tracking, ...)',
    'ZERO_GRAVITY number: 0.1 -> 0.11 #2':
        'undecided: 7 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, mt-richer, scorecard-mujoco, ...)',
    'INVERTED_FAST number: 1.0 -> 1.1':
        'undecided: 8 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (engine-tracking-1khz, engine-tracking-50hz, scorecard-delay, ...)',
    'INVERTED_FAST number: 10.0 -> 11.0':
        'undecided: 7 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_FAST number: 5.0 -> 5.5':
        'undecided: 7 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_FAST number: 1.0 -> 1.1 #2':
        'undecided: 7 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_FAST number: 0.75 -> 0.825':
        'undecided: 8 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (engine-tracking-1khz, engine-tracking-50hz, scorecard-delay, ...)',
    'INVERTED_FAST number: 1.75 -> 1.925':
        'undecided: 7 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (engine-tracking-50hz, scorecard-delay, scorecard-mujoco, ...)',
    'INVERTED_SLOW number: G -> 1.1 * G':
        "decided: all 43 readers ran and kept their verdicts; rho = xi + g0 sin(theta) stays far from 0 for any g0 near 9.81, every statement of section 5.2 about this motion is qualitative, and the paper prints no number computed from g. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'INVERTED_SLOW number: 5.0 -> 5.5':
        "decided: all 43 readers ran and kept their verdicts; the paper prints the duration and plots against it; what it says of the motion (a regular plan, its shape, larger torques for the faster transfer) holds for a 10 % longer one, and no printed number is computed from it. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'INVERTED_SLOW number: 0.0 -> 0.1 #2':
        "decided: all 43 readers ran and kept their verdicts; the compensator values at the knots are free parameters of the method (section 5.1: any choice that keeps (27)-(29)); the mutated value is another regular choice, and what the paper says of the resulting motion is qualitative. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'INVERTED_SLOW number: 0.0 -> 0.1 #3':
        "decided: all 43 readers ran and kept their verdicts; the compensator values at the knots are free parameters of the method (section 5.1: any choice that keeps (27)-(29)); the mutated value is another regular choice, and what the paper says of the resulting motion is qualitative. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'INVERTED_SLOW number: 0.0 -> 0.1 #4':
        "decided: all 43 readers ran and kept their verdicts; the compensator values at the knots are free parameters of the method (section 5.1: any choice that keeps (27)-(29)); the mutated value is another regular choice, and what the paper says of the resulting motion is qualitative. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'INVERTED_SLOW number: 0.0 -> 0.1 #5':
        "decided: all 43 readers ran and kept their verdicts; the compensator values at the knots are free parameters of the method (section 5.1: any choice that keeps (27)-(29)); the mutated value is another regular choice, and what the paper says of the resulting motion is qualitative. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'INVERTED_SLOW number: 10.0 -> 11.0':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_SLOW number: 5.0 -> 5.5 #2':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_SLOW number: 1.0 -> 1.1':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_SLOW number: 0.75 -> 0.825':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_SLOW number: 1.0 -> 1.1 #2':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_SLOW number: 1.75 -> 1.925':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'INVERTED_SLOW number: 1.0 -> 1.1 #3':
        'undecided: 3 readers left by the 10 s budget of the resumed run of 2026-12-18 19:50 UTC (scorecard-delay, scorecard-mujoco, scorecard-overall, ...)',
    'SWING_UP number: 0.0 -> 0.1 #3':
        "decided: all 45 readers ran and kept their verdicts; the compensator values at the knots are free parameters of the method (section 5.1: any choice that keeps (27)-(29)); the mutated value is another regular choice, and what the paper says of the resulting motion is qualitative. No evidence in the paper tells it from the printed number: equivalent for the paper's evidence, not in the computation",
    'SWING_UP number: 0.0 -> 0.1 #5':
        'undecided: 8 readers left by the 10 s budget of the resumed run of 2026-12-18 19:45 UTC (opt-zero-gravity, opt-inverted, scorecard-delay, ...)',
    'SWING_UP number: 1.0 -> 1.1 #2':
        'undecided: 13 readers left by the 10 s budget of the resumed run of 2026-12-18 19:45 UTC (fig15-knot, opt-zero-gravity, engine-closed-loop-limit, ...)',
    'SWING_UP number: 1.0 -> 1.1 #3':
        'undecided: 10 readers left by the 10 s budget of the resumed run of 2026-12-18 19:45 UTC (engine-tracking-1khz, engine-tracking-50hz, scorecard-delay, ...)',
    'SWING_UP number: 0.5 -> 0.55':
        'undecided: 10 readers left by the 10 s budget of the resumed run of 2026-12-18 19:45 UTC (engine-tracking-1khz, engine-tracking-50hz, scorecard-delay, ...)',
    'SWING_UP number: 20.0 -> 22.0':
        'undecided: 7 readers left by the 10 s budget of the resumed run of 2026-12-18 19:45 UTC (scorecard-delay, scorecard-mujoco, mt-mujoco, ...)',
}


def test_every_form_and_case_is_mutated_by_every_operator_that_applies():
    ms = pm.mutants()
    assert {m.target for m in ms} == set(pm.FORMS + pm.CASE_DATA)
    ops = {m.operator for m in ms}
    assert ops == {"sign", "integer", "sin/cos", "x/y", "drop", "number"}
    for form in pm.FORMS:       # the septic (25) has no trigonometry, (25) and (27)-(29) no x or y of a state
        assert {m.operator for m in ms if m.target == form} >= {"sign", "integer", "drop"}
        assert ("sin/cos" in {m.operator for m in ms if m.target == form}) == (form != "printed_septic")
    assert len({m.statement for m in ms}) == len(ms)
    assert len({m.key for m in ms}) == len(ms)


def _case_numbers():
    return [dataclasses.astuple(getattr(paper, n)) for n in ("ZERO_GRAVITY", "INVERTED_FAST", "INVERTED_SLOW", "SWING_UP")]


def test_a_mutant_is_in_place_inside_the_block_and_gone_after():
    before_septic = paper.printed_septic()[0]
    before_cases = _case_numbers()
    septic = next(m for m in pm.mutants() if m.target == "printed_septic" and m.change == "35 -> 36")
    with pm.applied(septic):
        assert paper.printed_septic()[0] != before_septic
    assert paper.printed_septic()[0] == before_septic
    tens = [m for m in pm.mutants() if m.target == "ZERO_GRAVITY" and m.change == "10.0 -> 11.0"]
    assert len(tens) == 2                         # T = 10 s and m1 = 10 kg
    for m in tens:
        with pm.applied(m):
            c = paper.ZERO_GRAVITY
            assert (c.T, c.masses[0]) in ((11.0, 10.0), (10.0, 11.0))
            assert paper.case_arm(c).masses[0] == c.masses[0]
    assert _case_numbers() == before_cases
    lengths = next(m for m in pm.mutants() if m.target == "LENGTHS" and m.change == "1.0 -> 1.1")
    with pm.applied(lengths):
        assert paper.K_PAPER == pytest.approx(2.2 / 3) and paper.SWING_UP.K == pytest.approx(2.2 / 3)
    assert paper.K_PAPER == 2.0 / 3.0 and paper.SWING_UP.lengths == (1.5, 1.5, 1.0)


def test_static_readers_include_what_a_claim_reads_at_run_time():
    """Each printed function wrapped to record its calls: what the claim calls is in its static readers."""
    by_id = {c.id: c for c in claims.all_claims()}
    for cid in ("eq25", "eq25v", "bc-5.1-5.2", "eq27-line", "eq28-leading", "eq15", "eq15-16"):
        called = set()
        saved = {name: getattr(paper, name) for name in pm.FORMS}
        try:
            for name, f in saved.items():
                setattr(paper, name, (lambda name, f: lambda *a, **k: called.add(name) or f(*a, **k))(name, f))
            by_id[cid].judge(by_id[cid].measure())
        finally:
            for name, f in saved.items():
                setattr(paper, name, f)
        assert called and called <= pm.readers()[cid], (cid, called, pm.readers()[cid])
    assert {"TRACKING_POLES", "TRACKING_GAINS"} <= pm.readers()["gains"]      # the judge reads the printed gains
    assert "printed_regularity" in pm.readers()["eq27-29"]                   # through studies.regularity
    # studies.cases.tracking_case takes its case by getattr(paper, name), name from TRACKING_CASES: every case
    # named there is read by the claims that start from it, and its cache is cleared under a case mutant
    from passive_last_joint.studies import cases

    named = {data for data, _ in cases.TRACKING_CASES.values()}
    assert named == {"ZERO_GRAVITY", "INVERTED_FAST", "INVERTED_SLOW", "SWING_UP"}
    for cid in ("engine-step", "engine-tracking-1khz", "robust-noise", "scorecard-overall"):
        assert named <= pm.readers()[cid], (cid, pm.readers()[cid])
    assert any(c is cases.tracking_case and "SWING_UP" in reads for c, reads in pm._caches())


def test_a_name_passed_to_getattr_is_a_read():
    from passive_last_joint.claims import printed_readers as R

    def by_constant():
        return getattr(paper, "SWING_UP")

    def by_variable(name):
        return getattr(paper, name)

    assert R._paper_reads(by_constant, set(R._dependent_modules())) == {"SWING_UP"}
    # a name computed from nothing in sight: every attribute of paper, printed forms and cases alike
    assert set(pm.FORMS + pm.CASE_DATA) <= R._paper_reads(by_variable, set(R._dependent_modules()))


def test_printed_keys_are_recorded_per_claim():
    keys = pm.printed_keys()
    assert keys["eq14"] == {"14"} and keys["eq23"] == {"23"} and "15" in keys["eq15-16"]


def test_a_mutant_leaves_the_mutation_machinerys_own_caches_in_place():
    """The mutants and the readers describe the code and the paper as transcribed: a mutant that cleared them had
    them computed again for every mutant (the readers' bytecode reading, and every reader of ``printed`` run again)."""
    from passive_last_joint.claims import printed_readers

    printed_readers.readers()
    pm.mutants()
    for target in ("printed", "SWING_UP", "LENGTHS"):
        pm._clear_caches(target)
    assert printed_readers.readers.cache_info().currsize == 1
    assert pm.mutants.cache_info().currsize == 1


def test_a_planted_equivalent_mutant_is_recognised_and_a_planted_wrong_one_killed():
    import ast
    import inspect

    original = ast.unparse(next(n for n in ast.parse(inspect.getsource(paper)).body
                                if isinstance(n, ast.FunctionDef) and n.name == "printed_septic"))
    old = "R(1, 2) * ddys * T ** 2"
    assert old in original
    # R(2, 4) is R(1, 2): the same printed value; R(1, 3) is not
    same = pm.Mutant("printed_septic", "integer", 0, "R(1, 2) -> R(2, 4)", original.replace(old, "R(2, 4) * ddys * T ** 2"))
    wrong = pm.Mutant("printed_septic", "integer", 0, "R(1, 2) -> R(1, 3)", original.replace(old, "R(1, 3) * ddys * T ** 2"))
    eq, killed = pm.run([same, wrong])
    assert eq.status == "equivalent" and not eq.ran
    assert killed.status == "killed" and killed.by in ("eq25", "eq25v") and "[Re] -> [¬Re]" in killed.how


@pytest.fixture(scope="module")
def results():
    return pm.all_results("forms")


def _assert_survivors_reviewed(results, reviewed, what, detail):
    """Every survivor of ``results`` is a key of ``reviewed``, and every key of it still survives."""
    survivors = {r.mutant.key: r for r in results if r.status == "survived"}
    unreviewed = sorted(set(survivors) - set(reviewed))
    assert not unreviewed, f"{len(unreviewed)} {what}:\n" + "\n".join(
        f"{k} ({detail(survivors[k])})" for k in unreviewed[:30])
    stale = sorted(set(reviewed) - set(survivors))
    assert not stale, f"reviewed survivors that are now killed or gone: {stale}"


def test_every_survivor_is_reviewed(results):
    _assert_survivors_reviewed(results, REVIEWED, "mutant(s) survive every claim that reads them",
                               lambda r: f"ran {r.ran}")


def test_the_kill_rate_counts_every_mutant(results):
    s = pm.summary(results)
    a = s["all"]
    forms = [m for m in pm.mutants() if m.target in pm.FORMS]
    assert a["mutants"] == len(forms) == a["killed"] + a["equivalent"] + a["survived"] == s["forms"]["mutants"]
    assert a["kill_rate"] == a["killed"] / (a["killed"] + a["survived"])
    assert sum(s["by_claim"].values()) == a["killed"]
    assert s["cases"]["mutants"] == 0        # the case data are not part of this run (all_results("cases"))


def test_a_stored_run_reads_back_as_it_was_written(tmp_path):
    ms = [m for m in pm.mutants() if m.target == "TRACKING_GAINS"][:2]
    results = (pm.MutantResult(ms[0], "killed", "gains", "[Re] -> [¬Re]", ("gains",), 0.25),
               pm.MutantResult(ms[1], "survived", ran=("gains", "fig7-rate"), seconds=20.5, left=("engine-step",)))
    path = tmp_path / "run.json"
    store.write(path, results, part="cases", date="2026-12-18", commit="abc", minutes=1.5, budget=20.0)
    assert store.load(path) == results
    assert store.header(path) == {"part": "cases", "date": "2026-12-18", "commit": "abc", "minutes": 1.5,
                                  "budget": 20.0}
    assert pm.summary(store.load(path))["cases"]["kill_rate"] == 0.5
    path.write_text(path.read_text().replace("printed-mutation/1", "other/1"))
    with pytest.raises(ValueError, match="not a printed-mutation record"):
        store.load(path)


def _budget_run(monkeypatch, done=None):
    """run() on one case-data mutant whose readers are five claims that wait 0.25 s each (wall time, no CPU)
    and then five that each use 0.4 s of CPU; with a budget of 1 s the ones that wait all run (waiting for a
    core or for I/O costs no CPU), and the CPU users run until the budget is spent: three of them."""
    from types import SimpleNamespace

    from passive_last_joint.claims import evaluation

    def waits():
        time.sleep(0.25)

    def spins():
        t = pm.cpu_seconds()
        while pm.cpu_seconds() - t < 0.4:
            sum(range(1000))

    claims_ = [SimpleNamespace(id=f"{kind}-{i}", measure=f, judge=lambda m: ("[Re]",), expected="[Re]")
               for kind, f in (("wait", waits), ("spin", spins)) for i in range(5)]
    monkeypatch.setattr(pm, "_claims_for", lambda mutant, changed: list(claims_))
    monkeypatch.setattr(evaluation, "result", lambda claim_id: SimpleNamespace(verdict="[Re]"))
    mutant = next(m for m in pm.mutants() if m.target == "TRACKING_GAINS")
    return pm.run([mutant], budget=1.0, done=done and {mutant.key: done})[0]


def test_a_kill_against_a_stale_expected_verdict_stops_the_run(monkeypatch):
    # the baseline is the expected verdict (test_claims holds every claim to it); a claim whose expected verdict is
    # not what it gives on the paper as transcribed would 'kill' every mutant: the kill is confirmed, and refused
    from types import SimpleNamespace

    from passive_last_joint.claims import evaluation

    stale = SimpleNamespace(id="stale", measure=lambda: None, judge=lambda m: ("[Re]",), expected="[¬Re]")
    monkeypatch.setattr(pm, "_claims_for", lambda mutant, changed: [stale])
    monkeypatch.setattr(evaluation, "result", lambda claim_id: SimpleNamespace(verdict="[Re]"))
    mutant = next(m for m in pm.mutants() if m.target == "TRACKING_GAINS")
    with pytest.raises(RuntimeError, match="stale: the verdict on the paper as transcribed is not the expected"):
        pm.run([mutant])
    monkeypatch.setattr(evaluation, "result", lambda claim_id: SimpleNamespace(verdict="[¬Re]"))
    assert pm.run([mutant])[0].status == "killed"


def test_the_case_budget_counts_cpu_time_not_wall_time(monkeypatch):
    r = _budget_run(monkeypatch)
    assert r.status == "survived"
    assert r.ran == tuple(f"wait-{i}" for i in range(5)) + ("spin-0", "spin-1", "spin-2")
    assert r.left == ("spin-3", "spin-4") and 1.2 <= r.seconds < 2.0


def test_a_resumed_mutant_skips_the_claims_it_has_met(monkeypatch):
    # done: the claims that already kept their verdict (a stored run's ran) are listed, not run again, and the
    # whole budget goes to the rest; had they run again, the waits alone would not change this, so the
    # skipped ones are the CPU users
    r = _budget_run(monkeypatch, done=("spin-0", "spin-1", "spin-2"))
    assert r.ran == ("spin-0", "spin-1", "spin-2") + tuple(f"wait-{i}" for i in range(5)) + ("spin-3", "spin-4")
    assert r.left == () and r.seconds < 1.0


def test_a_wall_clock_budget_would_stop_at_the_waiting_claims(monkeypatch):
    # the check above, broken: a budget counted in wall time (as before issue 20) is spent by the waiting
    # claims (four of them fill 1 s), and no claim that computes runs at all
    monkeypatch.setattr(pm, "cpu_seconds", time.perf_counter)
    r = _budget_run(monkeypatch)
    assert r.status == "survived" and set(r.ran) <= {f"wait-{i}" for i in range(5)}
    assert "spin-0" in r.left


@pytest.fixture(scope="module")
def stored_cases():
    return store.load(CASES_RECORD)


def test_the_stored_case_run_is_of_the_case_data_as_they_are(stored_cases):
    """Every case-data mutant of paper.py as it is now, and no other, has a result in the stored run:
    a changed number of a case makes this fail until ``make mutation-cases`` has run again."""
    now = {m.key: m.statement for m in pm.mutants() if m.target in pm.CASE_DATA}
    stored = {r.mutant.key: r.mutant.statement for r in stored_cases}
    assert stored == now
    assert store.header(CASES_RECORD)["part"] == "cases"


def test_every_survivor_of_the_stored_case_run_is_reviewed(stored_cases):
    _assert_survivors_reviewed(stored_cases, REVIEWED_CASES, "case-data mutant(s) survive the stored run",
                               lambda r: f"ran {len(r.ran)}, left {r.left}")


def test_a_decided_survivor_met_every_reader_it_has_now(stored_cases):
    """'decided' in a review means every claim that reads the mutated name today kept its verdict in the stored run:
    a reader found since (a new claim, a dynamic read) makes the mutant undecided again until it is resumed."""
    for r in stored_cases:
        if r.status == "survived":
            left = [c.id for c in pm._claims_for(r.mutant, {"value"}) if c.id not in r.ran]
            assert REVIEWED_CASES[r.mutant.key].startswith("decided") == (not left), (r.mutant.key, left)


def test_equal_printed_values_are_told_from_different_ones_exactly():
    """The look at one point says only 'differs', and only when sure; the exact reduction decides the rest."""
    import sympy as sp

    from passive_last_joint.claims.printed_values import differs
    from passive_last_joint.derivation import linearization as S

    c, s = sp.cos(S.theta), sp.sin(S.theta)
    assert not differs(S.xi * (c**2 + s**2), S.xi)                      # the same modulo cos^2 + sin^2 = 1
    assert not differs(sp.Matrix([S.K * c**2, 1]), sp.Matrix([S.K - S.K * s**2, 1]))
    assert differs(S.xi * c, S.xi * s)                                   # far apart at any point
    tiny = S.xi + sp.Rational(1, 10**40) * S.K                           # equal to 30 digits, not exactly
    assert differs(tiny, S.xi) and not differs({"a": [S.xi]}, {"a": [S.xi]})
    assert differs({"a": S.xi}, {"b": S.xi}) and differs([S.xi], [S.xi, S.xi])
