"""Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 removed
(Debian's Blender runs on the system Python 3.11): every BVH import fails with
"invalid mode: 'rU'". Searching by the action of an imported BVH needs the importer,
so the add-on drops the 'U' while it is enabled."""
import builtins

_patched = None


def _open_without_u(path, mode="r", *args, **kwargs):
    return builtins.open(path, mode.replace("U", ""), *args, **kwargs)


def apply():
    global _patched
    try:
        import io_anim_bvh.import_bvh as import_bvh
    except ImportError:
        return
    if "open" not in vars(import_bvh):
        import_bvh.open = _open_without_u
        _patched = import_bvh


def undo():
    global _patched
    if _patched is not None and vars(_patched).get("open") is _open_without_u:
        del _patched.open
    _patched = None
