"""Count the suite's fault-injection cases by pytest collection (the README's numbers).

    .venv/bin/python tests/fault_inventory.py          # counts per kind and per file
    .venv/bin/python tests/fault_inventory.py -v       # and every case

Two kinds, recognised by the words in a test's name:

* bad input tried and refused: a test case that hands the code an invalid scene, config, flag,
  file or path and checks that it is refused with a message (``bad``, ``invalid``, ``malformed``,
  ``refused``, ``rejected``, ``unknown``, ``too_few``, ``repeated``, ``impossible``,
  ``unsupported``, ...); since issue 26 also YAML read strictly (duplicate keys, YAML 1.1 octal
  and base-60 numbers, alias bombs, FIFOs, /dev/zero, huge and non-UTF-8 files, 400-digit
  integers), names with a trailing newline, periods that are not finite, options a solver would
  ignore, abbreviated options, non-ASCII LAMMPS folders and the quasi-2D command line's arguments
  (tests/test_bad_input.py);
* fault injected and survived: a test case that breaks the machinery (a failing write, fsync or
  rename, a kill, a broken library, a read-only file system, a closed pipe, Ctrl-C, a blow-up, an
  exhausted budget, a damaged record) and checks that nothing is lost or half-written; since
  issue 26 also records that are FIFOs, symlinks to /dev/zero or sparse 3 GB files, records
  edited with their checksum recomputed, scene folders and quarantines that are files
  (tests/test_faults.py), and Snakemake commands that run no job on a campaign with damaged
  records (tests/test_workflow_recovery.py).

Every collected case (one per parameter set) counts once; a property-based (hypothesis) test also
adds its ``max_examples`` generated inputs, read from its ``@settings``.  Slow tests are included.
"""
from __future__ import annotations

import argparse
import ast
import subprocess
import sys
from collections import Counter
from pathlib import Path

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent

#: words of a test's name (split at "_") and phrases in it that mark each kind
FAULT_WORDS = {"fault", "faults", "failed", "failure", "failures", "fails", "broken", "kill",
               "killed", "crash", "crashed", "interrupt", "interrupted", "ctrl", "closed",
               "corrupt", "corrupted", "truncated", "damaged", "tampered", "deleted", "blows",
               "lost", "stale", "sigterm", "sigint", "sigkill", "unencodable", "exhausted"}
FAULT_PHRASES = ("read_only", "hits_the_budget", "budget_failure", "full_disk", "disk_full", "no_partial")
BAD_WORDS = {"bad", "invalid", "malformed", "refused", "refuses", "refuse", "rejected", "rejects",
             "reject", "unknown", "repeated", "impossible", "unsupported", "nonsense", "reserved"}
BAD_PHRASES = ("too_few", "cannot_be_created", "that_is_a_file", "below_a_file", "with_a_quote",
               "over_the_memory_limit", "no_campaign")
#: names that match a word above but test something else (a test's ability to fail, a map's
#: unknown neighbour)
NOT_FAULTS = ("can_fail", "unknown_neighbour")


def collect() -> list[str]:
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", "slow or not slow",
                          "-p", "no:cacheprovider", str(TESTS)], capture_output=True, text=True,
                         cwd=REPO, timeout=600)
    ids = [l.strip() for l in out.stdout.splitlines() if "::" in l]
    if not ids:
        raise SystemExit(f"collection failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")
    return ids


def hypothesis_examples(path: Path) -> dict[str, int]:
    """test name -> max_examples of its @settings, for the hypothesis tests of one file."""
    tree = ast.parse(path.read_text())
    found = {}
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        given = any(isinstance(d, ast.Call) and getattr(d.func, "id", None) == "given"
                    for d in node.decorator_list)
        for d in node.decorator_list:
            if given and isinstance(d, ast.Call) and getattr(d.func, "id", None) == "settings":
                for kw in d.keywords:
                    if kw.arg == "max_examples" and isinstance(kw.value, ast.Constant):
                        found[node.name] = int(kw.value.value)
    return found


def kind_of(name: str) -> str | None:
    if any(x in name for x in NOT_FAULTS):
        return None
    words = set(name.split("_"))
    if words & FAULT_WORDS or any(x in name for x in FAULT_PHRASES):
        return "fault"
    if words & BAD_WORDS or any(x in name for x in BAD_PHRASES):
        return "bad input"
    return None


def inventory():
    rows = []
    examples: dict[tuple[str, str], int] = {}
    for node in collect():
        file, rest = node.split("::", 1)
        name = rest.split("[", 1)[0].split("::")[-1]
        kind = kind_of(name)
        if kind is None:
            continue
        if (file, name) not in examples:
            examples[(file, name)] = hypothesis_examples(REPO / file).get(name, 0)
        rows.append((kind, file, node, examples[(file, name)]))
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-v", "--verbose", action="store_true", help="list every case")
    args = p.parse_args(argv)
    rows = inventory()
    cases = Counter(k for k, *_ in rows)
    generated = Counter()
    for kind, file, node, n in rows:
        generated[kind] += n
    per_file = Counter((k, f) for k, f, *_ in rows)
    print(f"bad inputs tried and refused: {cases['bad input']} test cases"
          f" + {generated['bad input']} generated (hypothesis) inputs")
    print(f"faults injected and survived: {cases['fault']} test cases")
    for (kind, file), n in sorted(per_file.items()):
        print(f"  {kind:9s}  {n:4d}  {file}")
    if args.verbose:
        for kind, _, node, n in sorted(rows):
            print(f"{kind:9s}  {node}" + (f"  (+{n} generated)" if n else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
