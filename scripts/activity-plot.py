#!/usr/bin/python3
"""Plots a motion clip's joint trajectories against time, for labelling its changes of
activity by eye (tests/segment/data/activity_changes.tsv was labelled from these plots).

    scripts/activity-plot.py CLIP [CLIP...] [--out DIR] [--cuts INDEX]

Panels: hand and neck heights; root and foot heights; hand and foot spreads; the
shoulders' turn against the hips (side twists); the root's ground speed and how far
the neck comes down towards the root (bending over). One second per grid line. With
--cuts, the behaviours an index holds for the clip are drawn as red lines (leave them
out while labelling, so the labels do not follow the program's cuts).

Needs the puppetsearch Python module (docs/python.md; PUPPETSEARCH_PYTHON_DIR or the
release build) and matplotlib (Debian: python3-matplotlib)."""
import argparse
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

SOURCE = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, os.environ.get("PUPPETSEARCH_PYTHON_DIR", str(SOURCE / "build" / "release" / "python")))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("clips", nargs="+", help="motion files (.amc, .bvh, ...)")
    parser.add_argument("--out", default=".", help="folder for CLIP.png (default: here)")
    parser.add_argument("--cuts", help="an index whose behaviours of each clip are drawn")
    args = parser.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import puppetsearch as ps
    except ImportError as error:
        sys.exit(f"activity-plot: {error} (see the help for what it needs)")
    behaviours = []
    if args.cuts:
        cli = os.environ.get("PUPPETSEARCH_CLI", str(SOURCE / "build" / "release" / "src" / "cli" / "puppetsearch"))
        listed = subprocess.run([cli, "behaviors", "--db", args.cuts, "--json"], capture_output=True, text=True)
        if listed.returncode != 0:
            sys.exit(f"activity-plot: {listed.stderr.strip()}")
        behaviours = json.loads(listed.stdout)
    for clip in args.clips:
        try:
            motion = ps.read_motion(clip)
        except ps.Error as error:
            sys.exit(f"activity-plot: {error}")
        if motion["feature_joints"] is None:
            sys.exit(f"activity-plot: {clip}: not a humanoid the program can read")
        positions, joints, fps = motion["positions"], motion["feature_joints"], motion["fps"]
        up = "xyz".index(motion["up"].lstrip("-"))
        ground = [a for a in range(3) if a != up]
        at = {name: positions[:, index, :] for name, index in joints.items()}
        t = np.arange(positions.shape[0]) / fps
        shoulders = at["left_shoulder"] - at["right_shoulder"]
        hips = at["left_hip"] - at["right_hip"]
        a, b = ground
        turn = np.degrees(np.arctan2(shoulders[:, a] * hips[:, b] - shoulders[:, b] * hips[:, a],
                                     shoulders[:, a] * hips[:, a] + shoulders[:, b] * hips[:, b]))
        speed = np.linalg.norm(np.diff(at["root"][:, ground], axis=0), axis=1) * fps
        fig, ax = plt.subplots(5, 1, figsize=(22, 13), sharex=True)
        for name in ("left_hand", "right_hand", "neck"):
            ax[0].plot(t, at[name][:, up], label=f"{name} height")
        for name in ("root", "left_foot", "right_foot"):
            ax[1].plot(t, at[name][:, up], label=f"{name} height")
        ax[2].plot(t, np.linalg.norm(at["left_hand"] - at["right_hand"], axis=1), label="hand spread")
        ax[2].plot(t, np.linalg.norm(at["left_foot"] - at["right_foot"], axis=1), label="foot spread")
        ax[3].plot(t, turn, label="shoulders' turn against the hips (degrees)")
        ax[4].plot(t[1:], speed, label="root ground speed (m/s)")
        ax[4].plot(t, at["root"][:, up] - at["neck"][:, up] + 1.0, label="root height - neck height + 1 m")
        stem = pathlib.Path(clip).stem
        for row in ax:
            for b in behaviours:
                if b["stem"] == stem and b["start_frame"] > 0 and pathlib.Path(b["clip"]).suffix == pathlib.Path(clip).suffix:
                    row.axvline(b["start_frame"] / b["fps"], color="r", ls="--", lw=1)
            row.legend(loc="upper right")
            row.grid(True, alpha=0.3)
        ax[4].set_xticks(np.arange(0, t[-1] + 1, 1.0))
        ax[4].set_xlabel("seconds")
        ax[0].set_title(stem)
        plt.tight_layout()
        out = pathlib.Path(args.out) / f"{stem}.png"
        plt.savefig(out, dpi=60)
        plt.close(fig)
        print(out)


if __name__ == "__main__":
    main()
