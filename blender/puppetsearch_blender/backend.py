"""Finds the puppetsearch Python module and keeps the index open between searches."""
import os
import sys

import bpy


class UserError(Exception):
    """Bad input or set-up: shown in Blender's report area as it is."""


_index = None  # (path, modification time, puppetsearch.Index)


def addon_preferences(context):
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def module(context=None):
    """The puppetsearch module: from the folder in the add-on's preferences, else
    PUPPETSEARCH_PYTHON_DIR, else wherever Python finds an installed copy."""
    context = context or bpy.context
    prefs = addon_preferences(context)
    folders = [bpy.path.abspath(prefs.module_dir) if prefs and prefs.module_dir else "",
               os.environ.get("PUPPETSEARCH_PYTHON_DIR", "")]
    for folder in reversed([f for f in folders if f]):
        if os.path.isdir(folder) and folder not in sys.path:
            sys.path.insert(0, folder)
    try:
        import puppetsearch
    except ImportError as error:
        raise UserError("the puppetsearch Python module was not found: set its folder in the "
                        "add-on's preferences (Edit > Preferences > Add-ons > Puppetsearch) or "
                        f"PUPPETSEARCH_PYTHON_DIR ({error})") from None
    return puppetsearch


def user_errors():
    """The exception types whose message is for the user (no traceback)."""
    types = [UserError, OSError, ValueError]
    try:
        types.append(module().Error)
    except UserError:
        pass
    return tuple(types)


def open_index(context, path):
    """The index at path, opened (and loaded) once; reopened when the file changes."""
    global _index
    ps = module(context)
    path = bpy.path.abspath(path) if path else ""
    if not path:
        raise UserError("choose an index file first (made with `puppetsearch import`)")
    if not os.path.isfile(path):
        raise UserError(f"{path}: no such index file")
    mtime = os.path.getmtime(path)
    if _index is None or _index[0] != path or _index[1] != mtime:
        close_index()
        _index = (path, mtime, ps.Index(path))
    return _index[2]


def close_index():
    global _index
    if _index is not None:
        try:
            _index[2].close()
        finally:
            _index = None
