#!/usr/bin/env python3
"""Variants of hannover1 000-214 for checking that the mapper's defaults carry
(docs/mapping.md, "Robustness of the defaults"): the same scans as a robot that
stops less often, that starts elsewhere or drives the other way, and with worse
odometry. Each variant is a scan directory of symbolic links to the shared scans
(the .pose files are rewritten where the odometry changes) plus the revisit pairs
of ../shared/data/hannover1_3dtk_lum/revisits_000-214.txt renumbered for it.

   hannover_variants.py DATA OUT

DATA is ../shared/data, OUT a new directory. Variants (OUT/NAME/ and OUT/NAME.rev):
   every2, every3, every4   every n-th scan (steps of about 2.4 n m)
   from066                  scans 066-214
   reversed                 214 -> 000
   yaw2, yaw5, yaw10        a gyro bias: every odometry step turned by this many
                            degrees more about the vertical axis (dead reckoning
                            integrates it: after 214 steps 428-2140 degrees)
   scale13                  wheel slip: every odometry step's translation x 1.3
   back                     a run twice as long: 000 -> 214, then back 213 -> 000
                            with the return's scans resampled (70 % of the points,
                            +-1 cm uniform jitter, seeded) so that no return scan
                            equals its outbound one, and a gyro bias of 2 degrees
                            a step over the whole run; its revisit pairs are the
                            shared ones in either half plus every outbound scan
                            with its own return (k, 428 - k) at least 30 apart
A variant without a revisit pair (every4 has none) gets the pair "0 1", so that
`rescuemap eval --revisits` still reports the consecutive figures.

3DTK pose files: x y z in cm, then Euler angles in degrees, R = Rx Ry Rz, y up
(left-handed); the steps are composed in that frame, so no conversion is needed.
"""
import math
import os
import random
import sys


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mul3(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def pose(rx, ry, rz, t):
    r = mul3(mul3(rot_x(math.radians(rx)), rot_y(math.radians(ry))), rot_z(math.radians(rz)))
    return r, list(t)


def compose(a, b):
    (ra, ta), (rb, tb) = a, b
    return mul3(ra, rb), [sum(ra[i][k] * tb[k] for k in range(3)) + ta[i] for i in range(3)]


def inverse(a):
    r, t = a
    rt = [[r[j][i] for j in range(3)] for i in range(3)]
    return rt, [-sum(rt[i][k] * t[k] for k in range(3)) for i in range(3)]


def euler(r):  # R = Rx(a) Ry(b) Rz(c)
    b = math.asin(max(-1.0, min(1.0, r[0][2])))
    return math.degrees(math.atan2(-r[1][2], r[2][2])), math.degrees(b), math.degrees(math.atan2(-r[0][1], r[0][0]))


def read_pose(path):
    v = [float(x) for x in open(path).read().split()[:6]]
    return pose(v[3], v[4], v[5], v[:3])


def write_pose(path, p):
    r, t = p
    a, b, c = euler(r)
    with open(path, "w") as f:
        f.write(f"{t[0]:.6f} {t[1]:.6f} {t[2]:.6f}\n{a:.9f} {b:.9f} {c:.9f}\n")


def main(data, out):
    src = {}
    for sub in ("hannover1_scans000-065", "hannover1_scans066-214"):
        for name in os.listdir(os.path.join(data, sub)):
            if name.endswith(".asc"):
                src[int(name[4:7])] = os.path.join(data, sub, name[:-4])
    if sorted(src) != list(range(215)):
        sys.exit(f"hannover_variants: {data} does not hold hannover1 scans 000-214")
    pairs = []
    for line in open(os.path.join(data, "hannover1_3dtk_lum", "revisits_000-214.txt")):
        f = line.split()
        if len(f) >= 2 and not line.startswith("#"):
            pairs.append((int(f[0]), int(f[1])))
    odom = [read_pose(src[k] + ".pose") for k in range(215)]

    def variant(name, order, poses=None):
        d = os.path.join(out, name)
        os.makedirs(d)
        for k, o in enumerate(order):
            os.symlink(os.path.abspath(src[o] + ".asc"), os.path.join(d, f"scan{k:03d}.asc"))
            if poses is None:
                os.symlink(os.path.abspath(src[o] + ".pose"), os.path.join(d, f"scan{k:03d}.pose"))
            else:
                write_pose(os.path.join(d, f"scan{k:03d}.pose"), poses[k])
        where = {o: k for k, o in enumerate(order)}
        mine = sorted((min(where[i], where[j]), max(where[i], where[j])) for i, j in pairs if i in where and j in where)
        with open(d + ".rev", "w") as f:
            for i, j in mine or [(0, 1)]:
                f.write(f"{i} {j}\n")
        print(f"{name}: {len(order)} scans, {len(mine)} revisit pairs")

    def drifted(yaw_deg=0.0, scale=1.0, order=range(215)):
        bias = (rot_y(math.radians(yaw_deg)), [0.0, 0.0, 0.0])
        q = [odom[order[0]]]
        for a, b in zip(order, order[1:]):
            r, t = compose(inverse(odom[a]), odom[b])
            q.append(compose(compose(q[-1], bias), (r, [scale * x for x in t])))
        return q

    def there_and_back(name, yaw_deg):
        order = list(range(215)) + list(range(213, -1, -1))
        n = len(order)
        q = drifted(yaw_deg=yaw_deg, order=order)
        d = os.path.join(out, name)
        os.makedirs(d)
        rng = random.Random(12)
        for k, o in enumerate(order):
            asc = os.path.join(d, f"scan{k:03d}.asc")
            if k < 215:
                os.symlink(os.path.abspath(src[o] + ".asc"), asc)
            else:  # 3DTK .asc: x y z in cm per line
                with open(src[o] + ".asc") as f, open(asc, "w") as g:
                    for line in f:
                        v = line.split()
                        if len(v) < 3 or rng.random() >= 0.7:
                            continue
                        g.write(" ".join(f"{float(x) + rng.uniform(-1.0, 1.0):.2f}" for x in v[:3]) + "\n")
            write_pose(os.path.join(d, f"scan{k:03d}.pose"), q[k])
        mine = set()
        for i, j in pairs:  # the shared pairs in the outbound half and in the return
            mine.add((i, j))
            mine.add((n - 1 - j, n - 1 - i))
        for k in range(214):
            if n - 1 - k - k >= 30:
                mine.add((k, n - 1 - k))
        with open(d + ".rev", "w") as f:
            for i, j in sorted(mine):
                f.write(f"{i} {j}\n")
        print(f"{name}: {n} scans, {len(mine)} revisit pairs")

    for n in (2, 3, 4):
        variant(f"every{n}", list(range(0, 215, n)))
    variant("from066", list(range(66, 215)))
    variant("reversed", list(range(214, -1, -1)))
    for deg in (2, 5, 10):
        variant(f"yaw{deg}", list(range(215)), drifted(yaw_deg=deg))
    variant("scale13", list(range(215)), drifted(scale=1.3))
    there_and_back("back", 2.0)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    if os.path.exists(sys.argv[2]):
        sys.exit(f"hannover_variants: {sys.argv[2]} exists")
    main(sys.argv[1], sys.argv[2])
