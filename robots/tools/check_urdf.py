#!/usr/bin/env python3
"""Check robots/robovie-m.urdf against the facts the rest of gaitlab relies on.

Standard library only. Run from anywhere:

    python3 robots/tools/check_urdf.py [path/to/robovie-m.urdf]

It asserts:
  * 23 links and exactly the 22 revolute joints of fuzzy-nostd/src/joints.rs,
    forming the expected tree under the root link `pelvis`;
  * joint axes and limits (compared as f32, the way Rust reads them) as in
    joints.rs; effort and velocity present and positive;
  * every origin has rpy = 0 (so forward kinematics at zero angles is a sum
    of joint xyz), one box per link, visual = collision = inertial origin,
    and the solid-box inertia tensor;
  * total mass 1.900 kg;
  * in the standing pose (all angles 0) every box lies inside the
    65 (x) x 240 (y) x 290 (z) mm envelope, the soles lie at z = 0, and no
    two boxes overlap;
  * the spawn height written in the URDF header comment is the one computed;
  * robovie-m.servos.toml (next to the URDF) has every [servo] key, only
    known keys and joint names in [joints.<name>], and per joint the same
    torque_limit / speed_limit as the URDF's effort / velocity.
It prints a summary: masses, spawn height, extents, centre of mass.
"""

import math
import re
import struct
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

URDF = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "robovie-m.urdf"

TOTAL_MASS = 1.900
ENVELOPE_X = 0.065  # depth, centred on x = 0
ENVELOPE_Y = 0.240  # width, centred on y = 0
ENVELOPE_Z = 0.290  # height above the sole
EPS = 1e-9
SERVO_KEYS = ("stiffness", "damping", "torque_limit", "speed_limit",
              "deadband", "backlash", "latency", "armature", "gear_efficiency")


def f32(x):
    """x rounded to the nearest f32, as Rust's `str::parse::<f32>` does."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


HALF_PI = f32(math.pi / 2)  # core::f32::consts::FRAC_PI_2
SERVO = (-HALF_PI, HALF_PI)
LIMITS = {  # fuzzy-nostd/src/joints.rs, Joint::limits
    "waist_roll": (-0.6, 0.6),
    "waist_pitch": (-0.3, 1.0),
    "hip_yaw": (-0.6, 0.6),
    "hip_roll": (-0.5, 0.5),
    "hip_pitch": SERVO,
    "knee_pitch": (-0.05, HALF_PI),
    "ankle_pitch": SERVO,
    "ankle_roll": (-0.5, 0.5),
    "shoulder_pitch": SERVO,
    "shoulder_roll": SERVO,
    "shoulder_yaw": SERVO,
    "elbow_pitch": (-0.05, HALF_PI),
}
AXES = {  # derived from the sign-convention table in joints.rs
    "waist_roll": (-1, 0, 0),
    "waist_pitch": (0, 1, 0),
    "hip_yaw": (0, 0, 1),
    "hip_roll": (1, 0, 0),
    "hip_pitch": (0, -1, 0),
    "knee_pitch": (0, 1, 0),
    "ankle_pitch": (0, -1, 0),
    "ankle_roll": (1, 0, 0),
    "shoulder_pitch": (0, -1, 0),
    "shoulder_roll": (1, 0, 0),
    "shoulder_yaw": (0, 0, 1),
    "elbow_pitch": (0, -1, 0),
}


def expected_tree():
    """joint name -> (parent link, child link), in joints.rs index order."""
    tree = {
        "waist_roll": ("pelvis", "waist_link"),
        "waist_pitch": ("waist_link", "torso"),
    }
    for s in ("left", "right"):
        chain = [
            ("hip_yaw", "pelvis", f"{s}_hip_yaw_link"),
            ("hip_roll", f"{s}_hip_yaw_link", f"{s}_hip_roll_link"),
            ("hip_pitch", f"{s}_hip_roll_link", f"{s}_thigh"),
            ("knee_pitch", f"{s}_thigh", f"{s}_shin"),
            ("ankle_pitch", f"{s}_shin", f"{s}_ankle_link"),
            ("ankle_roll", f"{s}_ankle_link", f"{s}_foot"),
        ]
        for kind, parent, child in chain:
            tree[f"{s}_{kind}"] = (parent, child)
    for s in ("left", "right"):
        chain = [
            ("shoulder_pitch", "torso", f"{s}_shoulder_link"),
            ("shoulder_roll", f"{s}_shoulder_link", f"{s}_upper_arm"),
            ("shoulder_yaw", f"{s}_upper_arm", f"{s}_upper_arm_yaw_link"),
            ("elbow_pitch", f"{s}_upper_arm_yaw_link", f"{s}_forearm"),
        ]
        for kind, parent, child in chain:
            tree[f"{s}_{kind}"] = (parent, child)
    return tree


def kind_of(joint):
    return joint.split("_", 1)[1] if joint.startswith(("left_", "right_")) else joint


def vec(text, n=3):
    v = tuple(float(t) for t in text.split())
    assert len(v) == n, f"expected {n} numbers, got {text!r}"
    return v


def origin(elem, what):
    o = elem.find("origin")
    if o is None:
        return (0.0, 0.0, 0.0)
    rpy = vec(o.get("rpy", "0 0 0"))
    assert rpy == (0.0, 0.0, 0.0), f"{what}: rpy must be 0 0 0, is {rpy}"
    return vec(o.get("xyz", "0 0 0"))


def close(a, b, rel=1e-5, abs_=1e-12):
    return abs(a - b) <= max(abs_, rel * abs(b))


def main():
    text = URDF.read_text()
    root = ET.fromstring(text)
    assert root.tag == "robot", "root element must be <robot>"
    for tag in ("mesh", "transmission", "gazebo"):
        assert root.find(f".//{tag}") is None, f"unexpected <{tag}>"

    # ---- links: mass, box, inertia -------------------------------------
    links = {}
    for link in root.findall("link"):
        name = link.get("name")
        assert name not in links, f"duplicate link {name}"
        inertial = link.find("inertial")
        assert inertial is not None, f"{name}: no <inertial>"
        mass = float(inertial.find("mass").get("value"))
        assert mass > 0, f"{name}: mass must be positive"
        c_in = origin(inertial, f"{name} inertial")
        boxes = []
        for kind in ("visual", "collision"):
            elems = link.findall(kind)
            assert len(elems) == 1, f"{name}: expected one <{kind}>, found {len(elems)}"
            box = elems[0].find("geometry/box")
            assert box is not None, f"{name}: <{kind}> must be a <box>"
            boxes.append((origin(elems[0], f"{name} {kind}"), vec(box.get("size"))))
        assert boxes[0] == boxes[1], f"{name}: visual and collision boxes differ"
        (c_box, size) = boxes[0]
        assert c_in == c_box, f"{name}: inertial origin {c_in} is not the box centre {c_box}"
        assert all(s > 0 for s in size), f"{name}: box size must be positive"
        x, y, z = size
        want = {
            "ixx": mass * (y * y + z * z) / 12,
            "iyy": mass * (x * x + z * z) / 12,
            "izz": mass * (x * x + y * y) / 12,
            "ixy": 0.0, "ixz": 0.0, "iyz": 0.0,
        }
        inertia = inertial.find("inertia")
        for key, value in want.items():
            got = float(inertia.get(key))
            assert close(got, value), f"{name}: {key} = {got}, solid box gives {value:.6e}"
        links[name] = (mass, c_box, size)

    # ---- joints: names, tree, axes, limits -----------------------------
    tree = expected_tree()
    joints = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        assert name not in joints, f"duplicate joint {name}"
        assert joint.get("type") == "revolute", f"{name}: type must be revolute"
        parent = joint.find("parent").get("link")
        child = joint.find("child").get("link")
        xyz = origin(joint, f"joint {name}")
        axis = vec(joint.find("axis").get("xyz"))
        lim = joint.find("limit")
        assert lim is not None, f"{name}: no <limit>"
        for attr in ("lower", "upper", "effort", "velocity"):
            assert lim.get(attr) is not None, f"{name}: <limit> has no {attr}"
        joints[name] = dict(parent=parent, child=child, xyz=xyz, axis=axis,
                            lower=lim.get("lower"), upper=lim.get("upper"),
                            effort=float(lim.get("effort")),
                            velocity=float(lim.get("velocity")))

    assert len(joints) == 22, f"expected 22 revolute joints, found {len(joints)}"
    assert set(joints) == set(tree), (
        f"joint names differ: missing {sorted(set(tree) - set(joints))}, "
        f"unexpected {sorted(set(joints) - set(tree))}")
    assert len(links) == 23, f"expected 23 links, found {len(links)}"
    for name, (parent, child) in tree.items():
        j = joints[name]
        assert (j["parent"], j["child"]) == (parent, child), (
            f"{name}: connects {j['parent']} -> {j['child']}, expected {parent} -> {child}")
        assert parent in links and child in links, f"{name}: unknown link"
        kind = kind_of(name)
        assert j["axis"] == tuple(float(a) for a in AXES[kind]), (
            f"{name}: axis {j['axis']}, expected {AXES[kind]}")
        lo, hi = LIMITS[kind]
        for attr, want in (("lower", lo), ("upper", hi)):
            got = f32(float(j[attr]))
            assert got == f32(want), f"{name}: {attr} {j[attr]} is f32 {got!r}, joints.rs has {f32(want)!r}"
        assert j["effort"] > 0 and j["velocity"] > 0, f"{name}: effort and velocity must be positive"

    children = {j["child"] for j in joints.values()}
    roots = set(links) - children
    assert roots == {"pelvis"}, f"root link must be pelvis alone, roots are {sorted(roots)}"

    # ---- standing pose: forward kinematics at zero angles --------------
    frame = {"pelvis": (0.0, 0.0, 0.0)}  # relative to the pelvis frame for now
    pending = dict(joints)
    while pending:
        progressed = False
        for name, j in list(pending.items()):
            if j["parent"] in frame:
                p = frame[j["parent"]]
                frame[j["child"]] = tuple(a + b for a, b in zip(p, j["xyz"]))
                del pending[name]
                progressed = True
        assert progressed, f"joints not reachable from pelvis: {sorted(pending)}"

    def aabb(name, lift):
        _, c, s = links[name]
        f = frame[name]
        lo = tuple(f[i] + c[i] - s[i] / 2 + (lift if i == 2 else 0.0) for i in range(3))
        hi = tuple(f[i] + c[i] + s[i] / 2 + (lift if i == 2 else 0.0) for i in range(3))
        return lo, hi

    sole = min(aabb(n, 0.0)[0][2] for n in links)
    spawn = -sole  # pelvis frame height that puts the lowest point at z = 0
    boxes = {n: aabb(n, spawn) for n in links}
    for side in ("left", "right"):
        (lo, _) = boxes[f"{side}_foot"]
        assert abs(lo[2]) <= EPS, f"{side} sole at z = {lo[2]}, expected 0"
    lo_all = [min(b[0][i] for b in boxes.values()) for i in range(3)]
    hi_all = [max(b[1][i] for b in boxes.values()) for i in range(3)]
    for name, (lo, hi) in boxes.items():
        assert lo[0] >= -ENVELOPE_X / 2 - EPS and hi[0] <= ENVELOPE_X / 2 + EPS, f"{name}: x {lo[0]:.4f}..{hi[0]:.4f} outside envelope"
        assert lo[1] >= -ENVELOPE_Y / 2 - EPS and hi[1] <= ENVELOPE_Y / 2 + EPS, f"{name}: y {lo[1]:.4f}..{hi[1]:.4f} outside envelope"
        assert lo[2] >= -EPS and hi[2] <= ENVELOPE_Z + EPS, f"{name}: z {lo[2]:.4f}..{hi[2]:.4f} outside envelope"

    names = sorted(boxes)
    overlaps = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            (alo, ahi), (blo, bhi) = boxes[a], boxes[b]
            if all(alo[k] < bhi[k] - EPS and blo[k] < ahi[k] - EPS for k in range(3)):
                overlaps.append((a, b))
    assert not overlaps, f"boxes overlap in the standing pose: {overlaps}"

    m = re.search(r"SPAWN HEIGHT:.*?z\s*=\s*([0-9.]+)\s*m", text, re.S)
    assert m, "URDF header comment must state 'SPAWN HEIGHT: ... z = <h> m'"
    assert abs(float(m.group(1)) - spawn) <= EPS, f"header says spawn height {m.group(1)}, computed {spawn}"

    # ---- mass -----------------------------------------------------------
    total = sum(l[0] for l in links.values())
    assert abs(total - TOTAL_MASS) <= EPS, f"total mass {total!r}, expected {TOTAL_MASS}"
    com = [sum(l[0] * (frame[n][i] + l[1][i] + (spawn if i == 2 else 0.0)) for n, l in links.items()) / total
           for i in range(3)]

    # ---- servo constants ------------------------------------------------
    servos_path = URDF.with_name(URDF.name.replace(".urdf", ".servos.toml"))
    with open(servos_path, "rb") as fh:
        servos = tomllib.load(fh)
    assert set(servos) <= {"servo", "joints"}, f"{servos_path.name}: unknown tables {sorted(set(servos) - {'servo', 'joints'})}"
    defaults = servos["servo"]
    assert set(defaults) == set(SERVO_KEYS), f"[servo] keys {sorted(defaults)}, expected {sorted(SERVO_KEYS)}"
    overrides = servos.get("joints", {})
    for name, table in overrides.items():
        assert name in joints, f"[joints.{name}]: no such joint"
        assert set(table) <= set(SERVO_KEYS), f"[joints.{name}]: unknown keys {sorted(set(table) - set(SERVO_KEYS))}"
    for name, j in joints.items():
        model = {**defaults, **overrides.get(name, {})}
        for key in SERVO_KEYS:
            value = model[key]
            assert isinstance(value, (int, float)) and value >= 0, f"{name}: {key} = {value!r}"
        assert model["torque_limit"] == j["effort"], f"{name}: torque_limit {model['torque_limit']} != URDF effort {j['effort']}"
        assert model["speed_limit"] == j["velocity"], f"{name}: speed_limit {model['speed_limit']} != URDF velocity {j['velocity']}"

    # ---- report ---------------------------------------------------------
    def group_mass(pred):
        return sum(l[0] for n, l in links.items() if pred(n))
    leg = ("hip_yaw_link", "hip_roll_link", "thigh", "shin", "ankle_link", "foot")
    arm = ("shoulder_link", "upper_arm", "upper_arm_yaw_link", "forearm")
    print(f"{URDF}")
    print(f"  links {len(links)}, revolute joints {len(joints)} (names, tree, axes, limits as in joints.rs)")
    print(f"  total mass {total:.6f} kg  (pelvis {links['pelvis'][0]}, waist_link {links['waist_link'][0]}, "
          f"torso {links['torso'][0]}, legs {group_mass(lambda n: n.endswith(leg)):.3f}, "
          f"arms {group_mass(lambda n: n.endswith(arm)):.3f})")
    print(f"  spawn height (pelvis frame z in the standing pose) {spawn:.4f} m")
    print(f"  standing-pose extents: x {lo_all[0]:+.4f}..{hi_all[0]:+.4f}  y {lo_all[1]:+.4f}..{hi_all[1]:+.4f}  "
          f"z {lo_all[2]:+.4f}..{hi_all[2]:+.4f} m  (envelope 0.065 x 0.240 x 0.290)")
    print(f"  soles at z = 0: left {boxes['left_foot'][0][2]:+.1e}, right {boxes['right_foot'][0][2]:+.1e}; "
          f"no overlapping boxes")
    print(f"  centre of mass ({com[0]:+.4f}, {com[1]:+.4f}, {com[2]:.4f}) m")
    efforts = sorted({j["effort"] for j in joints.values()})
    for e in efforts:
        print(f"  effort {e} N*m: " + ", ".join(sorted({kind_of(n) for n, j in joints.items() if j['effort'] == e})))
    print(f"  {servos_path.name}: [servo] defaults + {len(overrides)} joint overrides; "
          f"torque/speed limits agree with the URDF")
    print("OK")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"FAIL: {e}", file=sys.stderr)
        sys.exit(1)
