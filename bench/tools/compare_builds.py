#!/usr/bin/env python3
"""Old build against new build, interleaved: runs OLD/bench_registration and NEW/bench_registration
alternately (--ours-only), then compares, per method row present in both, the iterations and
errors of every pair and the median time.

usage: compare_builds.py OLD_BIN_DIR NEW_BIN_DIR [--rounds N] [--out FILE.md] [-- extra bench flags]
"""
import json, os, statistics, subprocess, sys, tempfile


def run(bin_dir, extra, tag, k, work):
    out = os.path.join(work, f"{tag}{k}.json")
    cmd = [os.path.join(bin_dir, "bench_registration"), "--ours-only", "--repeat", "1", "--json", out] + extra
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        return json.load(f)


def rows(result):
    """(points, row name) -> method dict, our rows only."""
    return {(m["points"], m["search"]): m for m in result["methods"] if m.get("ours")}


def main():
    args = sys.argv[1:]
    extra = []
    if "--" in args:
        extra = args[args.index("--") + 1:]
        args = args[:args.index("--")]
    old_dir, new_dir = args[0], args[1]
    rounds = int(args[args.index("--rounds") + 1]) if "--rounds" in args else 3
    out_md = args[args.index("--out") + 1] if "--out" in args else None
    work = tempfile.mkdtemp(prefix="compare_builds_")
    old_runs, new_runs = [], []
    for k in range(rounds):  # interleaved, so load from other processes hits both alike
        old_runs.append(rows(run(old_dir, extra, "old", k, work)))
        new_runs.append(rows(run(new_dir, extra, "new", k, work)))
    lines = ["# Old build vs new build, interleaved", "",
             f"`{' '.join(['bench/tools/compare_builds.py', old_dir, new_dir, '--rounds', str(rounds)] + (['--'] + extra if extra else []))}`",
             f"({rounds} rounds, each bench_registration --ours-only --repeat 1 of the old then the new build)", "",
             "| points | method | pairs | same iterations | max iteration diff | max transl. error diff (mm) | old ms (median) | new ms (median) | new / old |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for key in old_runs[0]:
        if key not in new_runs[0]:
            lines.append(f"| {key[0]} | {key[1]} | – | row not in the new build | | | | | |")
            continue
        o, n = old_runs[0][key], new_runs[0][key]
        same = sum(1 for a, b in zip(o["pairs"], n["pairs"]) if a["iterations"] == b["iterations"])
        it_diff = max(abs(a["iterations"] - b["iterations"]) for a, b in zip(o["pairs"], n["pairs"]))
        err_diff = max(abs(a["translation_error_m"] - b["translation_error_m"]) for a, b in zip(o["pairs"], n["pairs"])) * 1000
        old_ms = statistics.median(r[key]["total_ms_median"] for r in old_runs)
        new_ms = statistics.median(r[key]["total_ms_median"] for r in new_runs)
        lines.append(f"| {key[0]} | {key[1]} | {len(o['pairs'])} | {same} | {it_diff} | {err_diff:.3f} | {old_ms:.0f} | {new_ms:.0f} | {new_ms / old_ms:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if out_md:
        with open(out_md, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
