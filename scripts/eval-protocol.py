#!/usr/bin/env python3
"""The evaluation protocol of docs/benchmarks.md: settings chosen on some seeds of one
simulated puppeteer, reported on other seeds of the other, and the reverse.

Runs `puppetsearch eval --json` for every puppeteer and level, seed and variant of the
settings (each result cached as a JSON file in OUT_DIR, so a second call only reads),
then prints markdown: per fold, the candidates' score on the tuning side, the one
chosen, and the report of the chosen one and today's default on the held-out side,
with the stage-with-one-or-two-limbs breakdown.

Usage: scripts/eval-protocol.py PROGRAM DB OUT_DIR [--targets N]
"""
import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

RUNS = [("angles", "careful"), ("angles", "novice"),
        ("effectors", "careful"), ("effectors", "novice"), ("effectors", "loose")]
TUNING_SEEDS = [1, 2]
REPORT_SEEDS = [3, 4]
METHODS = "dtw,dspm-pca,msm,sm-pca"
# Variants of the settings: name -> (extra eval options, methods they concern).
VARIANTS = {
    "defaults": ([], METHODS),
    "dtw band 0.15": (["--dtw-band", "0.15"], "dtw"),
    "rank fusion": ([], "fuse-dtw-msm"),  # MSM at the default weight, 0.25
    "rank fusion, weight 0.5": (["--fusion-weight", "0.5"], "fuse-dtw-msm"),
    "rank fusion, weight 1": (["--fusion-weight", "1"], "fuse-dtw-msm"),
}
DEFAULT = ("rank fusion", "fuse-dtw-msm", True, "auto")  # today's default of query and the page


def run(program, db, out, targets, puppeteer, level, seed, variant):
    options, methods = VARIANTS[variant]
    name = f"{puppeteer}-{level}-s{seed}-{variant.replace(' ', '_').replace('/', 'd').replace(',', '')}.json"
    path = out / name
    if not path.exists():
        command = [program, "eval", "--db", db, "--json", "--targets", str(targets), "--seed", str(seed),
                   "--methods", methods, "--puppeteer", puppeteer, "--level", level] + options
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            sys.exit(f"{' '.join(command)}: {result.stderr}")
        path.write_text(result.stdout)
    return json.loads(path.read_text())


def figures(report, c):
    ranks = [t["ranks"][c] for t in report["outcomes"]]
    stage = [t["ranks"][c] for t in report["outcomes"] if t["hold"] == "stage" and t["moved_limbs"] > 0]
    return ranks, stage


def summary(reports, key):
    """Mean rank, median, top 10 and stage-with-limbs mean rank of one candidate."""
    ranks, stage = [], []
    for report in reports:
        for c, config in enumerate(report["configs"]):
            if (config["method"], config["jvh"], config["limbs"]) == key:
                r, s = figures(report, c)
                ranks += r
                stage += s
    if not ranks:
        return None
    return {"mean": statistics.mean(ranks), "median": statistics.median(ranks),
            "top10": sum(r <= 10 for r in ranks) / len(ranks),
            "stage": statistics.mean(stage) if stage else float("nan"), "stage_n": len(stage)}


def stage_cell(v):
    return f"{v['stage']:.2f} ({v['stage_n']})" if v["stage_n"] else "-"


def candidates(results):
    keys = set()
    for (variant, _run, _seed), report in results.items():
        for config in report["configs"]:
            keys.add((variant, config["method"], config["jvh"], config["limbs"]))
    return sorted(keys)


def label(candidate):
    variant, method, jvh, limbs = candidate
    return f"{method}{' + Jvh' if jvh else ''}, {limbs} limbs" + ("" if variant == "defaults" else f", {variant}")


def side_score(results, candidate, runs, seeds):
    """The mean over the runs (puppeteer levels) of each level's mean rank: each level weighs the same."""
    per_run = {}
    for run_key in runs:
        reports = [results[(candidate[0], run_key, s)] for s in seeds]
        per_run[run_key] = summary(reports, candidate[1:])
    return statistics.mean(v["mean"] for v in per_run.values()), per_run


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("program")
    parser.add_argument("db")
    parser.add_argument("out", type=Path)
    parser.add_argument("--targets", type=int, default=0)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results = {}
    for variant in VARIANTS:
        for run_key in RUNS:
            for seed in TUNING_SEEDS + REPORT_SEEDS:
                results[(variant, run_key, seed)] = run(args.program, args.db, args.out, args.targets,
                                                        *run_key, seed, variant)
    all_candidates = candidates(results)
    for tune_on, report_on in (("angles", "effectors"), ("effectors", "angles")):
        tune_runs = [r for r in RUNS if r[0] == tune_on]
        report_runs = [r for r in RUNS if r[0] == report_on]
        print(f"\n### Chosen on the {tune_on} puppeteer (seeds {TUNING_SEEDS}), "
              f"reported on the {report_on} puppeteer (seeds {REPORT_SEEDS})\n")
        scored = sorted((side_score(results, c, tune_runs, TUNING_SEEDS)[0], c) for c in all_candidates)
        print("Tuning side, the ten best (mean over levels of the mean rank):\n")
        print("| candidate | tuning score | held-out score |\n|---|---:|---:|")
        for score, c in scored[:10]:
            held = side_score(results, c, report_runs, REPORT_SEEDS)[0]
            print(f"| {label(c)} | {score:.2f} | {held:.2f} |")
        chosen = scored[0][1]
        print(f"\nChosen: **{label(chosen)}**. Held out:\n")
        print("| candidate | level | mean rank | median | top 10 | stage, one or two limbs |")
        print("|---|---|---:|---:|---:|---:|")
        for c in (chosen, DEFAULT) if chosen != DEFAULT else (chosen,):
            _score, per_run = side_score(results, c, report_runs, REPORT_SEEDS)
            for (puppeteer, level), v in per_run.items():
                print(f"| {label(c)} | {puppeteer} {level} | {v['mean']:.2f} | {v['median']:.0f} | "
                      f"{100 * v['top10']:.0f}% | {stage_cell(v)} |")
    # Every configuration at the default settings on the held-out seeds, per level.
    print(f"\n### Every configuration, default settings (and rank fusion), seeds {REPORT_SEEDS}: mean rank / top 10\n")
    print("| configuration | " + " | ".join(f"{p} {l}" for p, l in RUNS) + " |")
    print("|---|" + "---:|" * len(RUNS))
    for c in all_candidates:
        if c[0] != "defaults" and not c[0].startswith("rank fusion"):
            continue
        cells = []
        for run_key in RUNS:
            v = summary([results[(c[0], run_key, s)] for s in REPORT_SEEDS], c[1:])
            cells.append(f"{v['mean']:.2f} / {100 * v['top10']:.0f}%")
        print(f"| {label(c)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
