"""``make mutate``: mutation testing of ``derive/`` and ``twor_sym/`` with mutmut, a seeded random sample of mutants.

mutmut (pinned in the ``dev`` extra: its version decides the mutants) generates every mutant of the two packages
(the generated code is not among them), about 17,000. At two to ten seconds each on this machine's two cores, all
of them take a day, so this runs a uniform random sample: the mutants ordered by a hash of a seed and their names,
the first ``--sample`` of them (180 by default, to fit 30 minutes here with mutmut's stats and clean run: 200 took
31). The score is estimated from the sample, with its 95 % (Wilson) interval.

It works on a copy of the checkout (``build/mutation/``: the files git tracks, and the compiled extensions), so the
checkout is never touched, with the ``[tool.mutmut]`` configuration of ``pyproject.toml`` (its test selection leaves
out the slowest tests, whose code the rest reaches too). A mutant counts as killed when a test fails or it
times out; as surviving when every test that reaches its function passes; as unreached ("no tests") when no
selected test calls its function. Survivors judged equivalent (they compute what the original computes) are
listed with the reason in ``tests/mutation_equivalent.toml`` and leave the denominator; every other survivor is
printed with its diff. The figures go to ``build/mutation/summary.json``.

    python tests/mutation.py [--sample N] [--seed S] [--jobs J] [--report]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

REPO = Path(__file__).resolve().parent.parent
WORK = REPO / "build" / "mutation"
EQUIVALENT = Path(__file__).with_name("mutation_equivalent.toml")
KILLED = {1, 3, 24, -24, 36, 152, 255}  # a failing test, pytest's internal error, a timeout (SIGXCPU, mutmut's)
SURVIVED, UNREACHED = {0}, {5, 33}
NO_MUTANT = "no-such-module.no_such_function__mutmut_0"


def _copy_checkout() -> None:
    """``build/mutation/``: the tracked files and the compiled extensions, replacing any earlier copy whole."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, check=True, capture_output=True).stdout
    names = [n for n in files.decode().split("\0") if n]
    names += [str(p.relative_to(REPO)) for p in (REPO / "twor_sym").glob("_fast_*.so")]
    if WORK.exists():
        shutil.rmtree(WORK)
    for name in names:
        source = REPO / name
        if source.is_file():
            target = WORK / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)


def _mutmut(*args: str) -> subprocess.CompletedProcess[str]:
    mutmut = Path(sys.executable).with_name("mutmut")
    return subprocess.run([str(mutmut), *args], cwd=WORK, text=True, capture_output=True)


def _exit_codes() -> dict[str, int | None]:
    """Every mutant's name and its last exit code (``None``: not run), from mutmut's files under ``mutants/``."""
    codes: dict[str, int | None] = {}
    for meta in sorted((WORK / "mutants").rglob("*.py.meta")):
        codes.update(json.loads(meta.read_text())["exit_code_by_key"])
    return codes


def _rank(seed: int, name: str) -> str:
    """A mutant's place in the sample's order: a hash of the seed and its name, so that a mutant of unchanged code
    keeps its place when other code changes (the sample of the next run is the same where the code is)."""
    return hashlib.sha256(f"{seed}:{name}".encode()).hexdigest()


def _changed_lines(name: str) -> tuple[list[str], list[str]]:
    """The lines a mutant removes and the lines it adds (stripped), from ``mutmut show``."""
    lines = _mutmut("show", name).stdout.splitlines()
    removed = [line[1:].strip() for line in lines if line.startswith("-") and not line.startswith("---")]
    added = [line[1:].strip() for line in lines if line.startswith("+") and not line.startswith("+++")]
    return removed, added


def _is_judged_change(name: str, judgement: dict[str, str]) -> bool:
    """Whether mutant ``name`` is still the change its judgement describes (its number moves with its function)."""
    removed, added = _changed_lines(name)
    return judgement["replaces"] in removed and (judgement["by"] in added or (not judgement["by"] and not added))


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of a proportion ``k / n``."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def main(argv: list[str] | None = None) -> int:
    """Run the sample and print its score; exit 1 if mutmut fails to run, 2 if it is not installed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=180, help="mutants to run (default 180)")
    parser.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="parallel workers (default 2)")
    parser.add_argument(
        "--report",
        action="store_true",
        help="only report the last run's results again (after judging survivors in mutation_equivalent.toml)",
    )
    args = parser.parse_args(argv)
    if args.sample < 1 or args.jobs < 1:
        parser.error("--sample and --jobs must be positive integers")

    if not Path(sys.executable).with_name("mutmut").exists():
        print(
            f"mutmut is not installed beside {sys.executable}: pip install -e '.[dev]' (make mutate does)",
            file=sys.stderr,
        )
        return 2
    if args.report:
        if not (WORK / "mutants" / "mutmut-stats.json").exists():
            parser.error(f"no run to report in {WORK}: run without --report first")
    else:
        _copy_checkout()
        # Generate every mutant and collect which tests reach which function (mutmut's stats). mutmut has no
        # command that stops there; given a name that matches no mutant, `run` stops right after, saying so.
        first = _mutmut("run", "--max-children", str(args.jobs), NO_MUTANT)
        if (
            "nothing matches" not in first.stdout + first.stderr
            or not (WORK / "mutants" / "mutmut-stats.json").exists()
        ):
            print(first.stdout[-4000:], first.stderr[-4000:], sep="\n", file=sys.stderr)
            return 1
    names = sorted(_exit_codes())
    sample = sorted(sorted(names, key=lambda name: _rank(args.seed, name))[: args.sample])
    if not args.report:
        print(f"{len(names)} mutants in derive/ and twor_sym/; running a sample of {len(sample)} (seed {args.seed})")
        run = _mutmut("run", "--max-children", str(args.jobs), *sample)
        if run.returncode != 0:
            print(run.stdout[-4000:], run.stderr[-4000:], sep="\n", file=sys.stderr)
            return 1

    codes = _exit_codes()
    equivalent = tomllib.loads(EQUIVALENT.read_text())["equivalent"] if EQUIVALENT.exists() else {}
    killed = [m for m in sample if codes[m] in KILLED]
    survived = [m for m in sample if codes[m] in SURVIVED]
    unreached = [m for m in sample if codes[m] in UNREACHED]
    other = [m for m in sample if m not in set(killed) | set(survived) | set(unreached)]
    stale = [m for m in survived + unreached if m in equivalent and not _is_judged_change(m, equivalent[m])]
    judged = [m for m in survived + unreached if m in equivalent and m not in stale]
    open_survivors = [m for m in survived + unreached if m not in judged]
    denominator = len(sample) - len(judged)
    low, high = wilson(len(killed), denominator)
    summary = {
        "mutants": len(names),
        "sample": len(sample),
        "seed": args.seed,
        "killed": len(killed),
        "survived": len(survived),
        "unreached": len(unreached),
        "other": {m: codes[m] for m in other},
        "equivalent": len(judged),
        "score": len(killed) / denominator if denominator else None,
        "score_95": [low, high],
        "by_package": {
            package: {
                "sample": sum(m.startswith(package + ".") for m in sample),
                "killed": sum(m.startswith(package + ".") for m in killed),
                "equivalent": sum(m.startswith(package + ".") for m in judged),
            }
            for package in ("derive", "twor_sym")
        },
        "survivors": open_survivors,
        "stale_judgements": stale,
    }
    (WORK / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    for m in open_survivors:
        judgement = " (its judgement in mutation_equivalent.toml is stale: another change now)" if m in stale else ""
        print(f"--- {'unreached' if m in unreached else 'survived'}: {m}{judgement}")
        print(_mutmut("show", m).stdout.strip())
    print(
        f"killed {len(killed)} of {denominator} non-equivalent sampled mutants: {100 * summary['score']:.1f} % "
        f"(95 % interval {100 * low:.1f}-{100 * high:.1f} %); {len(survived)} survived, {len(unreached)} unreached "
        f"by the selected tests, {len(judged)} of those judged equivalent ({len(stale)} stale judgements); "
        f"{len(other)} other ({WORK / 'summary.json'})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
