#!/usr/bin/env python3
"""Did a command change a tracked file? `make test` and `make demo` must leave a user's clone as it was (issue 20).

    python tools/tracked_files.py snapshot STATE   # before: the tracked files that differ from HEAD, with hashes
    python tools/tracked_files.py check STATE      # after: exit 1 naming every tracked file that changed since
    python tools/tracked_files.py check STATE --allow out/bench/demo.json   # a bench's own committed result

Compared per file, so a file the user had already edited counts only if the command changed it further, and
every changed file is named (not only "something differs"). Outside a git checkout (a tarball, an exported
tree) nothing can be compared: both commands say so and exit 3 (skipped, not passed silently).
Run from anywhere inside the checkout; STATE is a JSON file written by snapshot.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys

SKIPPED = "tracked-file check skipped: {} is not inside a git checkout"
EXIT_SKIPPED = 3


def _git(args, cwd):
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, check=False)


def top_level(cwd):
    """The checkout's top folder, or None outside a git work tree (or without git)."""
    try:
        proc = _git(["rev-parse", "--show-toplevel"], cwd)
    except OSError:
        return None
    return os.fsdecode(proc.stdout.strip()) if proc.returncode == 0 and proc.stdout.strip() else None


def dirty_files(top):
    """{path: sha256 of its content, or "deleted"} for every tracked file whose content differs from HEAD."""
    proc = _git(["diff", "HEAD", "--name-only", "-z", "--no-renames", "--"], top)
    if proc.returncode != 0:
        raise RuntimeError(f"git diff HEAD failed in {top}: {proc.stderr.decode(errors='replace').strip()}")
    state = {}
    for raw in proc.stdout.split(b"\0"):
        if not raw:
            continue
        path = os.fsdecode(raw)
        full = os.path.join(top, path)
        if os.path.isfile(full):
            with open(full, "rb") as f:
                state[path] = hashlib.sha256(f.read()).hexdigest()
        else:
            state[path] = "deleted"
    return state


def changed_since(before, after):
    """Paths whose state differs: newly modified or deleted, modified further, or restored to HEAD."""
    return sorted(p for p in set(before) | set(after) if before.get(p) != after.get(p))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("action", choices=("snapshot", "check"))
    ap.add_argument("state", help="JSON file: written by snapshot, read by check")
    ap.add_argument("--what", default="the command", help="what ran, for the message (e.g. 'make test')")
    ap.add_argument("--allow", action="append", default=[],
                    help="a tracked file the command writes on purpose (relative to the checkout's top; repeatable)")
    args = ap.parse_args(argv)
    top = top_level(os.getcwd())
    if top is None:
        print(SKIPPED.format(os.getcwd()))
        return EXIT_SKIPPED
    now = dirty_files(top)
    if args.action == "snapshot":
        with open(args.state, "w") as f:
            json.dump({"top": top, "dirty": now}, f, indent=1, sort_keys=True)
        return 0
    try:
        with open(args.state) as f:
            before = json.load(f)["dirty"]
    except (OSError, ValueError, KeyError) as e:
        print(f"tracked-file check: cannot read the snapshot {args.state}: {e}", file=sys.stderr)
        return 2
    allowed = {os.path.normpath(p) for p in args.allow}
    changed = [p for p in changed_since(before, now) if os.path.normpath(p) not in allowed]
    if changed:
        print(f"{args.what} changed {len(changed)} tracked file(s) (nothing it runs may write into the repository):")
        for path in changed:
            print(f"  {path}: {_how(path, before, now)}")
        return 1
    return 0


def _how(path, before, now):
    if path not in now:
        return "restored to its committed content"
    if now[path] == "deleted":
        return "deleted"
    return "modified" if path not in before else "modified again"


if __name__ == "__main__":
    sys.exit(main())
