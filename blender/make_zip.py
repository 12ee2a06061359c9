#!/usr/bin/env python3
"""Packs the add-on for Blender's Install... button:
   make_zip.py [OUT.zip]   (default: puppetsearch_blender.zip in the current folder)"""
import pathlib
import sys
import zipfile

folder = pathlib.Path(__file__).resolve().parent / "puppetsearch_blender"
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "puppetsearch_blender.zip")
with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
    for path in sorted(folder.glob("*.py")):
        archive.write(path, f"puppetsearch_blender/{path.name}")
print(out)
