"""Generated C: compiles with strict flags, runs, and matches the Python evaluation."""

import ctypes
import subprocess

import casadi as ca
import numpy as np

from exo_verify.cli.main import main
from exo_verify.compile_cache import compile_functions
from exo_verify.symbolic_model.codegen import STRICT_FLAGS, write_model_c


def test_generated_code_compiles_strictly_and_matches(default_model, tmp_path):
    result = write_model_c(default_model, tmp_path, "exo_model")
    names = sorted(p.name for p in result["files"].values())
    assert names == ["exo_model.c", "exo_model.h", "main.c"]
    header = (tmp_path / "exo_model.h").read_text()
    assert header.startswith("/* exo_model: M, C, G, inverse and forward dynamics (nominal parameters) of the "
                             "shipped exoskeleton.\n * joints of the shipped exoskeleton")
    assert " *   [0] shoulder_flexion_extension\n" in header and " *   [4] wrist_flexion_extension */" in header
    for fn in ("M", "C", "G", "inverse_dynamics", "forward_dynamics"):
        assert f"int {fn}(const casadi_real** arg" in header
    # the example program, strict flags
    exe = tmp_path / "example"
    subprocess.run(["gcc", *STRICT_FLAGS, str(tmp_path / "main.c"), str(tmp_path / "exo_model.c"),
                    "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    q = 0.2 * np.arange(1, 6)
    printed = np.array(out.split(":")[-1].split(), dtype=float)
    expected = np.array(default_model.forward_dynamics(q, np.zeros(5), np.zeros(5))).ravel()
    assert np.allclose(printed, expected, atol=1e-6)
    # the library, strict flags, loaded back with casadi.external
    lib = tmp_path / "libexo.so"
    subprocess.run(["gcc", *STRICT_FLAGS, "-fPIC", "-shared", str(tmp_path / "exo_model.c"), "-o", str(lib), "-lm"],
                   check=True, capture_output=True, text=True)
    ctypes.CDLL(str(lib))  # loads as a plain shared library too
    rng = np.random.default_rng(0)
    for fn in default_model.functions():
        ext = ca.external(fn.name(), str(lib))
        for _ in range(20):
            args = [rng.uniform(-2, 2, fn.size1_in(i)) for i in range(fn.n_in())]
            assert np.abs(np.array(ext(*args)) - np.array(fn(*args))).max() <= 1e-12


def test_compile_functions_caches_by_content(default_model, tmp_path):
    first = compile_functions([default_model.G], "g_only", cache=tmp_path)
    libs = list(tmp_path.glob("g_only_*.so"))
    assert len(libs) == 1
    mtime = libs[0].stat().st_mtime_ns
    again = compile_functions([default_model.G], "g_only", cache=tmp_path)
    assert libs[0].stat().st_mtime_ns == mtime  # reused, not rebuilt
    q = np.array([0.1, 0.5, -0.3, 1.0, 0.2])
    assert np.abs(np.array(first["G"](q)) - np.array(default_model.G(q))).max() < 1e-12
    assert np.abs(np.array(again["G"](q)) - np.array(default_model.G(q))).max() < 1e-12


def test_codegen_command(tmp_path, capsys):
    assert main(["codegen", "--out", str(tmp_path / "gen")]) == 0
    out = capsys.readouterr().out
    assert "gcc" in out and (tmp_path / "gen" / "exo_model.c").exists()
    assert main(["codegen", "--out", str(tmp_path / "gen2"), "--name", "not valid"]) == 2
    assert not (tmp_path / "gen2").exists()


def test_batch_function_matches_single_calls(default_model, tmp_path):
    from exo_verify.symbolic_model.batch import BatchFunction

    rng = np.random.default_rng(1)
    N = 1000  # not a multiple of the chunk: exercises the padded tail
    q, dq, tau = (rng.uniform(-1, 1, (N, 5)) for _ in range(3))
    fd = BatchFunction(default_model.forward_dynamics, chunk=256, threads=2, cache=tmp_path)
    out = fd(q, dq, tau)
    assert out.shape == (N, 5)
    for k in (0, 255, 256, 511, 999):
        assert np.abs(out[k] - np.array(default_model.forward_dynamics(q[k], dq[k], tau[k])).ravel()).max() < 1e-12
    Mb = BatchFunction(default_model.M, chunk=128, cache=tmp_path)(q)
    assert Mb.shape == (N, 25)
    assert np.abs(Mb[7].reshape(5, 5).T - np.array(default_model.M(q[7]))).max() < 1e-12  # column-major
