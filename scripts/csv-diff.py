#!/usr/bin/env python3
"""Compares two `fcm simulate` output folders CSV by CSV: for each file, the largest
difference of any column relative to that column's largest magnitude in the second folder,
and the column. How the last-bit changes in docs/performance.md were measured:

    fcm simulate --plots none --out A      # at one commit
    fcm simulate --plots none --out B      # at another
    python3 scripts/csv-diff.py A B
"""
import csv
import os
import sys


def column_floats(rows, j):
    try:
        return [float(r[j]) for r in rows[1:]]
    except ValueError:
        return None


def main(a_dir, b_dir):
    for name in sorted(f for f in os.listdir(a_dir) if f.endswith(".csv")):
        with open(os.path.join(a_dir, name)) as fa, open(os.path.join(b_dir, name)) as fb:
            a, b = list(csv.reader(fa)), list(csv.reader(fb))
        worst, where = 0.0, "-"
        for j, col in enumerate(a[0]):
            x, y = column_floats(a, j), column_floats(b, j)
            if x is None or y is None:
                continue
            scale = max(abs(v) for v in y) or 1.0
            d = max(abs(u - v) for u, v in zip(x, y)) / scale
            if d > worst:
                worst, where = d, col
        print(f"{name:28} {worst:.2e} {where}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: csv-diff.py DIR_A DIR_B")
    main(sys.argv[1], sys.argv[2])
