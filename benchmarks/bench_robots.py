"""Speed of the model on robots read from URDF (example-robot-data): UR5 and Panda (7 arm joints).

Prints, per robot:
  * seconds to derive the model (build_model), to generate its C code and to compile it
    (gcc -std=c99 -Wall -Wextra -Werror -O2, the flags of ``exo-verify codegen``), and their sum;
  * the CasADi instruction count of forward dynamics (after CSE) and nanoseconds per call of the
    generated C in a tight C loop, beside microseconds per call of Pinocchio's ``aba`` (C++,
    called from a Python loop: includes the Python call overhead, about 1 us) on the same URDF;
  * the growth of the forward-dynamics instruction count with the number of joints: the Panda
    chain cut after its first k joints, k = 2..7.

Run:  python benchmarks/bench_robots.py [--robots ur5,panda] [--calls 20000]
Needs example-robot-data, yourdfpy, pin and gcc.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_model import c_loop_ns  # noqa: E402

FILES = {"ur5": "ur_description/urdf/ur5_robot.urdf", "panda": "panda_description/urdf/panda.urdf",
         "ur10": "ur_description/urdf/ur10_robot.urdf", "kinova": "kinova_description/robots/kinova.urdf"}


def urdf_path(name: str, tmp: Path) -> Path:
    dist = metadata.distribution("example-robot-data")
    src = next(Path(dist.locate_file(f)) for f in dist.files if str(f).endswith(FILES[name]))
    if name != "panda":
        return src
    text = re.sub(r"<mimic[^>]*/>", "", src.read_text())      # the finger joints become fixed
    text = re.sub(r'(<joint name="panda_finger_joint\d" type=)"prismatic"', r'\1"fixed"', text)
    out = tmp / "panda_arm.urdf"
    out.write_text(text)
    return out


def build_and_compile(path: Path, tmp: Path) -> dict:
    from exo_verify.symbolic_model import build_model
    from exo_verify.symbolic_model.codegen import STRICT_FLAGS, write_model_c

    t0 = time.perf_counter()
    model = build_model(str(path))
    t1 = time.perf_counter()
    out = tmp / f"c_{path.stem}"
    write_model_c(model, out, "exo_model")
    t2 = time.perf_counter()
    subprocess.run(["gcc", *STRICT_FLAGS, "-c", str(out / "exo_model.c"), "-o", str(out / "exo_model.o")], check=True)
    t3 = time.perf_counter()
    return {"model": model, "derive_s": t1 - t0, "codegen_s": t2 - t1, "gcc_s": t3 - t2, "total_s": t3 - t0}


def pinocchio_aba_us(path: Path, calls: int) -> float:
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(0)
    qs = [pin.randomConfiguration(model) for _ in range(64)]
    v, tau = rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)
    t0 = time.perf_counter()
    for k in range(calls):
        pin.aba(model, data, qs[k & 63], v, tau)
    return (time.perf_counter() - t0) / calls * 1e6


def growth(model) -> list:
    from exo_verify.symbolic_model import build_model

    rows = []
    for k in range(2, model.n + 1):
        sub = dataclasses.replace(model.robot, links=model.robot.links[:k], name=f"{model.robot.name}[:{k}]")
        m = build_model(sub)
        rows.append((k, m.forward_dynamics.n_instructions(), m.inverse_dynamics.n_instructions()))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="ur5,panda")
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        print(f"{'robot':8s} {'n':>2s} {'derive s':>9s} {'C gen s':>8s} {'gcc s':>7s} {'total s':>8s} "
              f"{'FD instr':>9s} {'FD C ns/call':>13s} {'pin aba us/call (py loop)':>26s}")
        models = {}
        for name in args.robots.split(","):
            path = urdf_path(name, tmp)
            r = build_and_compile(path, tmp)
            models[name] = r["model"]
            ns = c_loop_ns(r["model"], reps=200_000)
            us = pinocchio_aba_us(path, args.calls)
            print(f"{name:8s} {r['model'].n:2d} {r['derive_s']:9.2f} {r['codegen_s']:8.2f} {r['gcc_s']:7.2f} "
                  f"{r['total_s']:8.2f} {r['model'].forward_dynamics.n_instructions():9d} {ns:13.0f} {us:26.2f}")
        base = models.get("panda") or next(iter(models.values()))
        print(f"\ninstruction count against the number of joints ({base.robot.name}, chain cut after joint k):")
        print(f"{'k':>2s} {'forward_dynamics':>17s} {'inverse_dynamics':>17s}")
        for k, fd, inv in growth(base):
            print(f"{k:2d} {fd:17d} {inv:17d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
