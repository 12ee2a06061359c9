"""Which joint of a rig is which of the 14 feature joints and the root, by name.

The same idea as the program's finder (docs/formats.md, Feature joints), for the bones
of the user's armature and the joints of a behaviour: names cut at `ns:` and `a|b`,
split into words, rig prefixes and numbers dropped, the side taken from l/left/r/right,
what remains looked up among each part's synonyms. A JSON map file in the CLI's
`--map` format ({"left_hand": "LeftWrist"}) overrides it."""
import json
import re

FEATURE_JOINTS = ("root", "neck", "head", "left_shoulder", "right_shoulder", "left_elbow",
                  "right_elbow", "left_hand", "right_hand", "left_hip", "right_hip",
                  "left_knee", "right_knee", "left_foot", "right_foot")

# Part -> names, best first. "shoulder" and "leg" are settled by the rig (below).
_PARTS = {
    "root": ("hips", "hip", "pelvis"),
    "neck": ("neck", "lowerneck"),
    "head": ("head",),
    "shoulder": ("upperarm", "uparm", "arm", "shldr", "humerus", "shoulder"),
    "elbow": ("forearm", "lowerarm", "loarm", "radius", "elbow"),
    "hand": ("hand", "wrist"),
    "hip": ("upleg", "upperleg", "thigh", "femur", "hip"),
    "knee": ("shin", "lowerleg", "loleg", "calf", "tibia", "knee", "leg"),
    "foot": ("foot", "ankle"),
}
_PREFIXES = {"mixamorig", "bip", "bip01", "bip001", "cc", "base", "def", "b", "jnt", "bn",
             "bone", "sk", "rig", "valvebiped", "armature"}
_HELPERS = {"twist", "roll", "end", "nub", "tip", "top", "ik", "fk", "pole", "target",
            "ctrl", "org", "mch", "site"}
_SIDES = {"l": "left", "left": "left", "r": "right", "right": "right"}


def words(name):
    """Lower-case words of a joint name, without namespace, path, prefixes or numbers."""
    name = name.rsplit(":", 1)[-1].rsplit("|", 1)[-1]
    name = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    found = [w.lower() for w in re.split(r"[^A-Za-z]+", name) if w]
    while found and found[0] in _PREFIXES and len(found) > 1:
        found.pop(0)
    return found


def describe(name):
    """(side or None, joined part words, is a helper) of a joint name."""
    parts = words(name)
    side = None
    rest = []
    known = {s for names in _PARTS.values() for s in names}
    for w in parts:
        if w in _SIDES and side is None:
            side = _SIDES[w]
            continue
        for glued in ("left", "right", "l", "r"):
            if side is None and w.startswith(glued) and w[len(glued):] in known:
                side = _SIDES[glued]
                w = w[len(glued):]
                break
        rest.append(w)
    helper = any(w in _HELPERS for w in rest)
    return side, "".join(w for w in rest if w not in _HELPERS), helper


def find_feature_joints(names, parents):
    """{feature joint: index into names} for the joints found by name."""
    described = [describe(n) for n in names]
    found = {}
    for joint in FEATURE_JOINTS:
        side, part = joint.split("_") if "_" in joint else (None, joint)
        synonyms = list(_PARTS[part])
        has = {s: any(d[0] == side and d[1] == s for d in described) for s in synonyms}
        # Mixamo's LeftShoulder is the collar when LeftArm is there; its LeftLeg the
        # shin under LeftUpLeg.
        if part == "shoulder" and (has["arm"] or has["upperarm"]):
            synonyms.remove("shoulder")
        if part == "knee" and not any(d[0] == side and d[1] in ("upleg", "upperleg") for d in described):
            synonyms.remove("leg")
        best = None
        for i, (s, p, helper) in enumerate(described):
            if s != side or p not in synonyms:
                continue
            key = (helper, synonyms.index(p), depth(parents, i))
            if best is None or key < best[0]:
                best = (key, i)
        if best is not None:
            found[joint] = best[1]
    if "root" not in found and "left_hip" in found and "right_hip" in found:
        found["root"] = common_ancestor(parents, found["left_hip"], found["right_hip"])
    return {k: v for k, v in found.items() if v is not None}


def depth(parents, i):
    d = 0
    while parents[i] >= 0:
        i = parents[i]
        d += 1
    return d


def common_ancestor(parents, a, b):
    chain = set()
    while a >= 0:
        chain.add(a)
        a = parents[a]
    while b >= 0 and b not in chain:
        b = parents[b]
    return b if b >= 0 else None


def read_map_file(path):
    """A `--map` file's {feature joint: joint name}; errors name the file."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as error:
        raise ValueError(f"{path}: cannot read the bone map: {error.strerror}") from None
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}:{error.lineno}:{error.colno}: not JSON: {error.msg}") from None
    if not isinstance(data, dict) or not all(isinstance(v, str) for v in data.values()):
        raise ValueError(f'{path}: a bone map is a JSON object such as {{"left_hand": "LeftWrist"}}')
    unknown = [k for k in data if k not in FEATURE_JOINTS]
    if unknown:
        raise ValueError(f"{path}: unknown feature joint '{unknown[0]}' (known: {', '.join(FEATURE_JOINTS)})")
    return data


def map_rig(names, parents, overrides=None):
    """The rig's feature joints, found by name, with the map's entries on top."""
    found = find_feature_joints(names, parents)
    for joint, name in (overrides or {}).items():
        if name not in names:
            raise ValueError(f"the bone map names '{name}' for {joint}, which the armature does not have")
        found[joint] = names.index(name)
    return found
