#!/usr/bin/env python3
"""Mean signed error of the consecutive steps of TUM pose files against a reference, poses matched
by order: a systematic per-step bias (a pitch that makes a map climb) shows here, where ATE and
drift only show its sum. Plain Python, no packages.

usage: step_bias.py REFERENCE.txt NAME=ESTIMATED.txt ...   (prints a markdown table; NAME may hold "=")
"""
import math
import sys


def load(path):
    poses = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        v = [float(x) for x in line.split()]
        poses.append((v[1:4], (v[7], v[4], v[5], v[6])))  # t, q = (w, x, y, z)
    return poses


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def qconj(q):
    return (q[0], -q[1], -q[2], -q[3])


def rotate(q, v):
    w, x, y, z = qmul(qmul(q, (0.0, *v)), qconj(q))
    return (x, y, z)


def relative(a, b):  # a^-1 * b
    qi = qconj(a[1])
    d = [b[0][k] - a[0][k] for k in range(3)]
    return (rotate(qi, d), qmul(qi, b[1]))


def rpy(q):  # roll about x, pitch about y, yaw about z (degrees), of a small rotation
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [math.degrees(a) for a in (roll, pitch, yaw)]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    reference = load(sys.argv[1])
    print("| poses | steps | mean x cm | mean y cm | mean z cm | mean roll deg | mean pitch deg | mean yaw deg |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for arg in sys.argv[2:]:
        name, path = arg.rsplit("=", 1)
        estimated = load(path)
        if len(estimated) != len(reference):
            sys.exit(f"{path}: {len(estimated)} poses, the reference {len(reference)}")
        sums = [0.0] * 6
        for i in range(1, len(reference)):
            e = relative(estimated[i - 1], estimated[i])
            r = relative(reference[i - 1], reference[i])
            err = relative(r, e)  # the reference step's inverse times the estimated step
            for k in range(3):
                sums[k] += err[0][k] * 100
            for k, a in enumerate(rpy(err[1])):
                sums[3 + k] += a
        n = len(reference) - 1
        m = [s / n for s in sums]
        print(f"| {name} | {n} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} | {m[3]:.3f} | {m[4]:.3f} | {m[5]:.3f} |")


if __name__ == "__main__":
    main()
