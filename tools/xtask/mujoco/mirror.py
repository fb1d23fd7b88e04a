"""The MuJoCo mirror of gaitlab's simulated robot, and its cost per trial.

Run by `cargo xtask bench sim --vs-mujoco` (with the venv the xtask installs
under target/); by hand:

    python mirror.py --urdf robots/robovie-m.urdf \
        --servos robots/robovie-m.servos.toml --trace walk.csv \
        --model nominal --driven waist_roll,waist_pitch,... [--runs 5] \
        [--physics-hz 160] [--control-hz 80] [--write-mjcf out.xml]

The MJCF is generated from the project's URDF and servo profile, the same
files the Rapier simulation reads:

- one MuJoCo body per URDF link, with the link's mass, centre of mass and
  inertia, and its box; the root (pelvis) on a free joint, placed as gaitlab
  places it (the soles 0.5 mm above the floor);
- `--model nominal`: the joints not listed in `--driven` are welded (the
  child body carries no joint), as the `nominal` model freezes and merges
  them; `--model full`: every joint is a hinge on its servo;
- a servo is a position actuator with the profile's stiffness as `kp` and its
  torque limit as `forcerange`, the profile's damping as joint damping and
  its armature as joint armature (per-joint overrides applied), the URDF's
  joint limits as joint ranges;
- a floor plane that only the robot's boxes touch (no contact between the
  robot's own boxes), friction 0.9 on the soles and 0.5 on the other boxes
  (MuJoCo takes the larger of the two geoms' coefficients: the floor's is 0);
- physics at `--physics-hz` with the `implicitfast` integrator and MuJoCo's
  default solver (Newton, up to 100 iterations, early exit), gravity 9.81.

What differs from gaitlab's Rapier model (printed with the figures):

- contacts: MuJoCo's soft convex contacts (pyramidal friction cones, solref
  0.02 s) against Rapier's PGS contact solver with one iteration and a
  friction "multiply" rule;
- servo integration: MuJoCo's position actuator applies kp * (target - q)
  explicitly, clamped to the torque limit, with the joint damping implicit
  (implicitfast); gaitlab's servo is Rapier's implicit joint spring with the
  rest point clamped to torque_limit / stiffness, plus the servo model's
  latency (here: the targets are delayed by the same whole number of physics
  steps), speed limit, deadband, backlash and gear friction (here: not
  modelled).

The trace's joint targets (one row per control tick, the 22 joint-name
columns of `gaitlab trial walk --trace`) are replayed open loop with
`mujoco.rollout`, each held for physics_hz / control_hz steps, on one thread.
Prints one line `mujoco model=<m> dof=<nv> ms=<best wall> cpu_ms=<best CPU>
x_mm=<forward distance> z_mm=<final pelvis height> steps=<n>`.
"""

import argparse
import csv
import math
import sys
import time
import tomllib
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
from mujoco import rollout


def floats(text, default="0 0 0"):
    return [float(v) for v in (text if text is not None else default).split()]


def rpy_to_quat(rpy):
    """URDF fixed-axis roll-pitch-yaw as a MuJoCo quaternion (w, x, y, z)."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def origin_of(element):
    origin = element.find("origin") if element is not None else None
    if origin is None:
        return [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    return floats(origin.get("xyz")), rpy_to_quat(floats(origin.get("rpy")))


def fmt(values):
    return " ".join(f"{v:.9g}" for v in values)


def servo_specs(path):
    with open(path, "rb") as f:
        profile = tomllib.load(f)
    base = profile["servo"]
    overrides = profile.get("joints", {})
    return lambda joint: {**base, **overrides.get(joint, {})}


def standing_root_height(links, parent_joint, joints):
    """-(lowest box corner) at zero angles, in the root frame (as gaitlab)."""

    def link_position(name):
        position = [0.0, 0.0, 0.0]
        while name in parent_joint:
            joint = joints[parent_joint[name]]
            xyz, _ = origin_of(joint)
            position = [a + b for a, b in zip(position, xyz)]
            name = joint.find("parent").get("link")
        return position

    lowest = math.inf
    for name, link in links.items():
        base = link_position(name)
        for collision in link.findall("collision"):
            box = collision.find("geometry/box")
            xyz, _ = origin_of(collision)
            size = floats(box.get("size"))
            lowest = min(lowest, base[2] + xyz[2] - 0.5 * size[2])
    return -lowest


def mjcf(urdf_path, servos_path, model, driven, physics_hz):
    """The MJCF text and the actuated joints' names, in actuator order."""
    robot = ET.parse(urdf_path).getroot()
    links = {link.get("name"): link for link in robot.findall("link")}
    joints = {joint.get("name"): joint for joint in robot.findall("joint")}
    parent_joint = {j.find("child").get("link"): name for name, j in joints.items()}
    children = {}
    for name, joint in joints.items():
        children.setdefault(joint.find("parent").get("link"), []).append(name)
    (root,) = [name for name in links if name not in parent_joint]
    spec = servo_specs(servos_path)
    actuated = []
    lines = []

    def body(link_name, depth):
        link = links[link_name]
        pad = "  " * depth
        inertial = link.find("inertial")
        ipos, iquat = origin_of(inertial)
        mass = float(inertial.find("mass").get("value"))
        i = inertial.find("inertia")
        g = lambda k: float(i.get(k, 0))  # noqa: E731
        tensor = np.array(
            [[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]]
        )
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, np.array(iquat))
        rotation = rotation.reshape(3, 3)
        tensor = rotation @ tensor @ rotation.T  # in the link's frame, as MJCF's fullinertia
        full = [tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]
        lines.append(f'{pad}<inertial pos="{fmt(ipos)}" mass="{mass}" fullinertia="{fmt(full)}"/>')
        for collision in link.findall("collision"):
            xyz, quat = origin_of(collision)
            half = [0.5 * s for s in floats(collision.find("geometry/box").get("size"))]
            friction = 0.9 if link_name.endswith("_foot") else 0.5
            lines.append(
                f'{pad}<geom type="box" size="{fmt(half)}" pos="{fmt(xyz)}" quat="{fmt(quat)}" '
                f'contype="1" conaffinity="0" friction="{friction} 0.005 0.0001" density="0"/>'
            )
        for joint_name in children.get(link_name, []):
            joint = joints[joint_name]
            child = joint.find("child").get("link")
            xyz, quat = origin_of(joint)
            lines.append(f'{pad}<body name="{child}" pos="{fmt(xyz)}" quat="{fmt(quat)}">')
            if model == "full" or joint_name in driven:
                axis = floats(joint.find("axis").get("xyz"))
                limit = joint.find("limit")
                s = spec(joint_name)
                lines.append(
                    f'{pad}  <joint name="{joint_name}" type="hinge" axis="{fmt(axis)}" '
                    f'range="{limit.get("lower")} {limit.get("upper")}" limited="true" '
                    f'damping="{s["damping"]}" armature="{s["armature"]}"/>'
                )
                actuated.append(joint_name)
            body(child, depth + 1)
            lines.append(f"{pad}</body>")

    height = standing_root_height(links, parent_joint, joints) + 0.0005
    lines.append(f'    <body name="{root}" pos="0 0 {height:.9g}">')
    lines.append("      <freejoint/>")
    body(root, 3)
    lines.append("    </body>")
    actuators = []
    for name in actuated:
        s = spec(name)
        limit = joints[name].find("limit")
        actuators.append(
            f'    <position joint="{name}" kp="{s["stiffness"]}" '
            f'forcerange="{-s["torque_limit"]} {s["torque_limit"]}" forcelimited="true" '
            f'ctrlrange="{limit.get("lower")} {limit.get("upper")}" ctrllimited="true"/>'
        )
    text = "\n".join(
        [
            f'<mujoco model="{robot.get("name")}-{model}">',
            '  <compiler angle="radian" autolimits="true"/>',
            f'  <option timestep="{1.0 / physics_hz:.9g}" integrator="implicitfast" gravity="0 0 -9.81"/>',
            "  <worldbody>",
            '    <geom name="floor" type="plane" size="0 0 1" contype="1" conaffinity="1" friction="0 0 0"/>',
            *lines,
            "  </worldbody>",
            "  <actuator>",
            *actuators,
            "  </actuator>",
            "</mujoco>",
        ]
    )
    return text, actuated


def read_targets(path, joints):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return np.array([[float(row[j]) for j in joints] for row in rows], dtype=np.float64)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", required=True)
    parser.add_argument("--servos", required=True)
    parser.add_argument("--trace", required=True)
    parser.add_argument("--model", choices=["nominal", "full"], required=True)
    parser.add_argument("--driven", default="", help="comma-separated joints the nominal model simulates")
    parser.add_argument("--physics-hz", type=int, default=160)
    parser.add_argument("--control-hz", type=int, default=80)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--threads", type=int, default=0, help="also time a batch of 8 trials per thread")
    parser.add_argument("--write-mjcf")
    args = parser.parse_args()

    driven = set(filter(None, args.driven.split(",")))
    text, actuated = mjcf(args.urdf, args.servos, args.model, driven, args.physics_hz)
    if args.write_mjcf:
        with open(args.write_mjcf, "w") as f:
            f.write(text + "\n")
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)

    substeps = args.physics_hz // args.control_hz
    targets = read_targets(args.trace, actuated)
    control = np.repeat(targets, substeps, axis=0)
    # gaitlab's servo latency, in whole physics steps (as sim/src/servo.rs rounds it).
    spec = servo_specs(args.servos)
    delay = [round(spec(j)["latency"] * args.physics_hz) for j in actuated]
    for k, d in enumerate(delay):
        if d > 0:
            control[:, k] = np.concatenate([np.zeros(d), control[:-d, k]])
    control = control[np.newaxis, :, :]

    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    initial = np.empty(mujoco.mj_stateSize(model, state_spec))
    mujoco.mj_getState(model, data, initial, state_spec)
    initial = initial[np.newaxis, :]

    best_wall, best_cpu, state = math.inf, math.inf, None
    for _ in range(args.runs):
        wall, cpu = time.perf_counter(), time.thread_time()
        state, _ = rollout.rollout(model, data, initial, control)
        best_cpu = min(best_cpu, (time.thread_time() - cpu) * 1e3)
        best_wall = min(best_wall, (time.perf_counter() - wall) * 1e3)

    # The state is [time, qpos, qvel, ...]: the pelvis x and z at the end.
    final = state[0, -1]
    x_mm = (final[1] - initial[0, 1]) * 1e3
    z_mm = final[3] * 1e3
    batch = ""
    if args.threads > 0:
        datas = [mujoco.MjData(model) for _ in range(args.threads)]
        trials = 8 * args.threads
        start = time.perf_counter()
        rollout.rollout(model, datas, np.repeat(initial, trials, axis=0), control)
        seconds = time.perf_counter() - start
        batch = f" batch_trials={trials} batch_threads={args.threads} batch_s={seconds:.3f}"
    print(
        f"mujoco model={args.model} dof={model.nv} ms={best_wall:.1f} cpu_ms={best_cpu:.1f} "
        f"x_mm={x_mm:.1f} z_mm={z_mm:.1f} steps={control.shape[1]}{batch}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
