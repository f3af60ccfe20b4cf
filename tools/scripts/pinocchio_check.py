"""Recomputes a `learner report` CSV with pinocchio, an independent rigid-body library.

Usage: python pinocchio_check.py ROBOT.urdf REPORT.csv [REPORT.csv ...]

The robot comes from the URDF that `learner export-urdf` writes, as a free-flying tree rooted at
the trunk. Each report row gives the trunk pose and its world-frame velocity and acceleration,
every joint's q, dq_ and ddq_, the floor reaction on each foot (force, and moment about the sole
centre), the ZMP, the centre of mass and `tau_<joint>`. For every row this script checks:

- kinematics: the root foot's sole (the stance foot's; in double support the foot at the row's
  `stance_x/y`) lies flat on the floor (z = 0) at the row's stance place and yaw and does not
  move (velocity and acceleration zero); in double support every sole corner of the other foot
  is within the learner's contact tolerance (5 mm) of the floor; pinocchio's centre of mass
  equals `com_*`;
- the ZMP two ways: from the total floor wrench that pinocchio's RNEA needs for the row's
  motion (no contact forces given), and from the reported foot reactions' centre of pressure;
- the torques: RNEA with the reported foot reactions as external forces leaves no wrench on the
  free-flyer (the reactions balance the motion: FC1) and gives `tau_<joint>`.

It prints the largest disagreement of each check and exits 1 when one exceeds its tolerance.
The learner's own code is not used: only its URDF and its CSV.
"""

import csv
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

# Tolerances: the CSV carries every value to full f64 precision (shortest round-trip form), so
# both routes agree to round-off (measured: 1e-14 or better); these leave five orders of room
# for other tables and summation orders.
TOLERANCE = {
    "root sole height": 1e-9,  # m
    "root sole tilt": 1e-9,  # rad
    "root sole place": 1e-9,  # m
    "root sole yaw": 1e-9,  # rad
    "root sole velocity": 1e-10,  # m/s and rad/s
    "root sole acceleration": 1e-9,  # m/s² and rad/s²
    # The learner's GC1 contact tolerance (robot file `contact.tolerance`, 5 mm): the other
    # foot is placed by the played curve, not held on the floor.
    "other sole corners' height (double support)": 5e-3,  # m
    "other sole tilt (double support, reported only)": float("inf"),  # rad
    "centre of mass": 1e-9,  # m
    "ZMP (RNEA floor wrench)": 1e-10,  # m
    "ZMP (foot reactions' centre of pressure)": 1e-10,  # m
    "free-flyer residual with the reactions": 1e-9,  # N and N·m
    "joint torque": 1e-9,  # N·m
}


def sole_centre(urdf_path, foot_link):
    """The sole centre in the foot link's frame: under the collision box's centre."""
    root = ET.parse(urdf_path).getroot()
    for link in root.findall("link"):
        if link.get("name") != foot_link:
            continue
        col = link.find("collision")
        xyz = [float(v) for v in col.find("origin").get("xyz").split()]
        size = [float(v) for v in col.find("geometry/box").get("size").split()]
        return np.array([xyz[0], xyz[1], xyz[2] - size[2] / 2.0])
    raise SystemExit(f"{urdf_path}: no link {foot_link!r} with a collision box")


def sole_corners(urdf_path, foot_link):
    """The four sole corners' offsets from the sole centre, in the foot link's frame."""
    root = ET.parse(urdf_path).getroot()
    for link in root.findall("link"):
        if link.get("name") == foot_link:
            size = [float(v) for v in link.find("collision/geometry/box").get("size").split()]
            hx, hy = size[0] / 2.0, size[1] / 2.0
            return [np.array([sx * hx, sy * hy, 0.0]) for sx in (-1, 1) for sy in (-1, 1)]
    raise SystemExit(f"{urdf_path}: no link {foot_link!r} with a collision box")


def check(urdf_path, csv_path):
    model = pin.buildModelFromUrdf(urdf_path, pin.JointModelFreeFlyer())
    data = model.createData()
    joints = [model.names[j] for j in range(2, model.njoints)]
    foot = {side: model.getFrameId(f"{side}_foot") for side in ("l", "r")}
    foot_joint = {side: model.frames[foot[side]].parentJoint for side in ("l", "r")}
    sole = {side: sole_centre(urdf_path, f"{side}_foot") for side in ("l", "r")}
    corners = {side: sole_corners(urdf_path, f"{side}_foot") for side in ("l", "r")}

    worst = {name: 0.0 for name in TOLERANCE}
    where = {}
    rows = 0

    def note(name, value, t):
        if value > worst[name]:
            worst[name] = value
            where[name] = t

    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            rows += 1
            g = lambda k: float(row[k])  # noqa: E731
            t = g("t")
            rot = pin.rpy.rpyToMatrix(g("trunk_roll"), g("trunk_pitch"), g("trunk_yaw"))
            pos = np.array([g("trunk_x"), g("trunk_y"), g("trunk_z")])
            v_w = np.array([g("trunk_vx"), g("trunk_vy"), g("trunk_vz")])
            w_w = np.array([g("trunk_wx"), g("trunk_wy"), g("trunk_wz")])
            a_w = np.array([g("trunk_ax"), g("trunk_ay"), g("trunk_az")])
            al_w = np.array([g("trunk_alphax"), g("trunk_alphay"), g("trunk_alphaz")])

            q = pin.neutral(model)
            v = np.zeros(model.nv)
            a = np.zeros(model.nv)
            q[:3] = pos
            q[3:7] = pin.Quaternion(rot).coeffs()  # x, y, z, w
            # The free-flyer's velocity is the spatial velocity in the trunk's own frame; its
            # acceleration the time derivative of that, hence the − ω × v term.
            v_l, w_l = rot.T @ v_w, rot.T @ w_w
            v[:3], v[3:6] = v_l, w_l
            a[:3] = rot.T @ a_w - np.cross(w_l, v_l)
            a[3:6] = rot.T @ al_w
            for name in joints:
                jm = model.joints[model.getJointId(name)]
                q[jm.idx_q] = g(name)
                v[jm.idx_v] = g(f"dq_{name}")
                a[jm.idx_v] = g(f"ddq_{name}")

            pin.forwardKinematics(model, data, q, v, a)
            pin.updateFramePlacements(model, data)

            # Kinematics: the root foot (the one the learner's kinematics start from: the
            # stance foot, in double support the one at the row's stance place) flat on the
            # floor at its place and at rest; in double support the other foot's sole corners
            # within the contact tolerance of the floor.
            support = row["support"]
            place = np.array([g("stance_x"), g("stance_y")])
            centres = {s: data.oMf[foot[s]].act(sole[s]) for s in ("l", "r")}
            if support == "double":
                root = min(("l", "r"), key=lambda s: np.linalg.norm(centres[s][:2] - place))
            else:
                root = {"left": "l", "right": "r"}[support]
            frame = data.oMf[foot[root]]
            note("root sole height", abs(centres[root][2]), t)
            note("root sole tilt", np.linalg.norm(frame.rotation[:, 2] - [0, 0, 1]), t)
            yaw = np.arctan2(frame.rotation[1, 0], frame.rotation[0, 0])
            note("root sole place", np.linalg.norm(centres[root][:2] - place), t)
            note("root sole yaw", abs(yaw - g("stance_yaw")), t)
            vel = pin.getFrameVelocity(model, data, foot[root], pin.LOCAL_WORLD_ALIGNED)
            acc = pin.getFrameClassicalAcceleration(
                model, data, foot[root], pin.LOCAL_WORLD_ALIGNED
            )
            note("root sole velocity", np.linalg.norm(vel.vector), t)
            note("root sole acceleration", np.linalg.norm(acc.vector), t)
            if support == "double":
                other = "r" if root == "l" else "l"
                oframe = data.oMf[foot[other]]
                heights = [abs(oframe.act(sole[other] + c)[2]) for c in corners[other]]
                note("other sole corners' height (double support)", max(heights), t)
                tilt = np.linalg.norm(oframe.rotation[:, 2] - [0, 0, 1])
                note("other sole tilt (double support, reported only)", tilt, t)

            com = pin.centerOfMass(model, data, q)
            note("centre of mass", np.linalg.norm(com - [g("com_x"), g("com_y"), g("com_z")]), t)

            # ZMP from the floor wrench RNEA needs (free-flyer part, trunk frame → world).
            tau0 = pin.rnea(model, data, q, v, a)
            floor = data.oMi[1].act(pin.Force(tau0[:6]))
            fz, mx, my = floor.linear[2], floor.angular[0], floor.angular[1]
            zmp = np.array([-my / fz, mx / fz])
            zmp_report = np.array([g("zmp_x"), g("zmp_y")])
            note("ZMP (RNEA floor wrench)", np.linalg.norm(zmp - zmp_report), t)

            # The reported foot reactions: their centre of pressure, and RNEA with them.
            fext = pin.StdVec_Force()
            for _ in range(model.njoints):
                fext.append(pin.Force.Zero())
            total_f, total_m = np.zeros(3), np.zeros(3)
            for side in ("l", "r"):
                force = np.array([g(f"{side}_foot_f{c}") for c in "xyz"])
                moment = np.array([g(f"{side}_foot_m{c}") for c in "xyz"])
                centre = data.oMf[foot[side]].act(sole[side])
                about_origin = np.cross(centre, force) + moment
                total_f += force
                total_m += about_origin
                fext[foot_joint[side]] += data.oMi[foot_joint[side]].actInv(
                    pin.Force(force, about_origin)
                )
            cop = np.array([-total_m[1] / total_f[2], total_m[0] / total_f[2]])
            note("ZMP (foot reactions' centre of pressure)", np.linalg.norm(cop - zmp_report), t)

            tau = pin.rnea(model, data, q, v, a, fext)
            note("free-flyer residual with the reactions", np.abs(tau[:6]).max(), t)
            for name in joints:
                jm = model.joints[model.getJointId(name)]
                note("joint torque", abs(tau[jm.idx_v] - g(f"tau_{name}")), t)

    tolerance = TOLERANCE
    failed = False
    print(f"{csv_path}: {rows} rows, pinocchio {pin.__version__}")
    for name, value in worst.items():
        ok = value <= tolerance[name]
        failed |= not ok
        at = f" at t = {where[name]:.4f} s" if name in where else ""
        print(f"  {'ok  ' if ok else 'FAIL'} {name}: {value:.3e} (tolerance {tolerance[name]:.0e}){at}")
    if rows == 0:
        print("  FAIL no rows")
        failed = True
    return not failed


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    ok = all([check(sys.argv[1], path) for path in sys.argv[2:]])
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
