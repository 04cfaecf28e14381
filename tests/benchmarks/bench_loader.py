"""Benchmark: load and check of large URDFs (linear time), with Pinocchio's URDF parser in the same run.

Run: ``.venv/bin/python tests/benchmarks/bench_loader.py [--repeat 3]``. Prints, per file, the seconds of
``screwcli.load`` (the strict parse and the chain), of ``screwcli.analysis.validate.check`` (every leaf's chain), and
of two peers: yourdfpy's own ``URDF.load`` of the file and Pinocchio's ``buildModelFromXML`` (urdfdom). Never
fails on time.

The files (tests/synthetic.py): a 10,000-link star, a 10,000-joint chain, 3,000 chained mimics, a comb of
1,000 leaves. Before the linear-time rework, check of the star took over 60 s, load of the chain 12 s, of the
mimics 44 s, and check of the comb 12.5 s.
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import synthetic  # noqa: E402
import yourdfpy  # noqa: E402
from common import best_of  # noqa: E402

import screwcli  # noqa: E402
from screwcli.analysis import validate  # noqa: E402

# (name, the URDF, the tip to load, whether Pinocchio can read it: its URDF parser recurses once per joint of
# depth and overflows the C stack, a segmentation fault, somewhere between 2,000 and 3,000 joints deep)
CASES = [
    ("star of 10,000 links", lambda: synthetic.star(10_000), "l9999", True),
    ("chain of 10,000 joints", lambda: synthetic.serial(10_000), None, False),
    ("3,000 chained mimics", lambda: synthetic.mimics(3_000), None, False),
    ("comb of 1,000 leaves", lambda: synthetic.comb(1_000), "t1000", True),
]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="take the best of this many runs")
    args = ap.parse_args(argv)
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
    screwcli.load("planar_2r")  # imports (lxml, numpy) before timing
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, make, tip, pin_reads in CASES:
            text = make()
            path = Path(tmp) / "robot.urdf"
            path.write_text(text)
            p = str(path)
            t_load = best_of(lambda p=p, tip=tip: screwcli.load(p, tip=tip), args.repeat)
            t_check = best_of(lambda p=p: validate.check(p), args.repeat)
            t_ydf = best_of(lambda p=p: yourdfpy.URDF.load(p, build_scene_graph=False, load_meshes=False), args.repeat)
            t_pin = (best_of(lambda text=text: pin.buildModelFromXML(text), args.repeat) if pin and pin_reads
                     else float("nan"))
            rows.append((name, len(text) / 1e6, t_load, t_check, t_ydf, t_pin))
    print(f"screw load/check of large URDFs, best of {args.repeat}; {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}")
    print(f"{'file':<24} {'MB':>5} {'load s':>7} {'check s':>8} {'yourdfpy s':>11} {'pinocchio s':>12}")
    for name, mb, tl, tc, ty, tp in rows:
        pin_s = f"{tp:12.3f}" if tp == tp else f"{'(crashes)':>12}"
        print(f"{name:<24} {mb:5.2f} {tl:7.3f} {tc:8.3f} {ty:11.3f} {pin_s}")
    print("yourdfpy: yourdfpy.URDF.load of the file alone (no scene graph, no meshes), the floor of a load that "
          "uses it")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
