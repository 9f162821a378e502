"""The Python package against the CLI: one call of every function gives the CLI's --json numbers
to 1e-12; arrays have the documented shapes and dtypes; bad input raises ValueError; a landscape
DataFrame round-trips through CSV. The CLI is $BUBBLY_BIN or target/release/bubbly."""

import json
import os
import pathlib
import subprocess
import warnings

import numpy as np
import pytest

import bubbly

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("BUBBLY_BIN", str(ROOT / "target" / "release" / "bubbly"))


def cli(*args, code=0):
    p = subprocess.run([BIN, *args, "--json"], capture_output=True, text=True)
    assert p.returncode == code, p.stderr
    return json.loads(p.stdout)


def close(a, b, path=""):
    """Nested equality, numbers to 1e-12 relative."""
    if isinstance(a, dict):
        assert set(a) == set(b), (path, set(a) ^ set(b))
        for k in a:
            close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= 1e-12 * max(1.0, abs(a)), (path, a, b)
    else:
        assert a == b, (path, a, b)


def result_of(r):
    d = r.to_dict()
    d.pop("input"), d.pop("version")
    return d


def test_core_tip_vm_tip_screened_equal_the_cli():
    pairs = [
        (bubbly.core(n=5, gamma=0.65, half_angle_deg=10, a=0.4),
         cli("core", "--n", "5", "--gamma", "0.65", "--half-angle-deg", "10", "--a", "0.4")),
        (bubbly.tip_vm(gamma=0.9), cli("tip-vm", "--gamma", "0.9")),
        (bubbly.tip(gamma=1.2, k_ico="off"), cli("tip", "--gamma", "1.2", "--k-ico", "off")),
        (bubbly.screened(gamma=0.9, gamma_defect=0.6, rbg_over_h=4),
         cli("screened", "--gamma", "0.9", "--gamma-defect", "0.6", "--rbg-over-h", "4")),
        (bubbly.screened(gamma=0.9, line_tension=0.05, bndry_faces="five"),
         cli("screened", "--gamma", "0.9", "--line-tension", "0.05", "--bndry-faces", "five")),
    ]
    for r, c in pairs:
        close(result_of(r), c["result"])
        assert r.version == c["version"]
    assert bubbly.tip_vm(gamma=0.9).half_angle_deg > 0


def test_critical_point_and_curve_equal_the_cli():
    r = bubbly.critical(5, 0.9, 5.0)
    close(result_of(r), cli("critical", "--n", "5", "--gamma", "0.9", "--rbg-over-h", "5")["result"])
    c = bubbly.critical(6, 0.9, np.linspace(3, 8, 3))
    want = cli("critical", "--n", "6", "--gamma", "0.9", "--rbg-over-h", "3:8:3")["result"]
    assert isinstance(c.gamma_defect_crit, np.ndarray) and c.gamma_defect_crit.shape == (3,)
    close(c.gamma_defect_crit.tolist(), [p["gamma_defect_crit"] for p in want["curve"]])
    close(c.rbg_over_h.tolist(), [3.0, 5.5, 8.0])


def test_landscape_arrays_and_frame_round_trip(tmp_path):
    h = np.linspace(0, 20, 11)
    a = np.linspace(0.05, 0.5, 7)
    l = bubbly.landscape("tip", gamma=0.9, half_angle_deg=h, a=a)
    assert l.half_angle_deg.shape == (11,) and l.a.shape == (7,)
    for arr in (l.energy, l.delta_e):
        assert isinstance(arr, np.ma.MaskedArray) and arr.shape == (11, 7) and arr.dtype == np.float64
        assert not np.isnan(arr.data).any()
    assert l.feasible.dtype == bool and (l.feasible == ~l.energy.mask).all()
    out = tmp_path / "l.csv"
    c = cli("landscape", "--scene", "tip", "--gamma", "0.9", "--grid", "11x7",
            "--half-angle-deg", "0:20", "--a", "0.05:0.5", "--out", str(out))
    close(l.reference_energy, c["result"]["reference_energy"])
    import pandas as pd
    df = l.to_frame()
    cli_df = pd.read_csv(out)
    assert list(df.columns) == list(cli_df.columns)
    for col in df.columns:
        np.testing.assert_allclose(df[col].to_numpy(float), cli_df[col].to_numpy(float),
                                   rtol=1e-12, atol=1e-14, equal_nan=True)
    df.to_csv(tmp_path / "py.csv", index=False)
    back = pd.read_csv(tmp_path / "py.csv")
    pd.testing.assert_frame_equal(back, df, check_exact=False, rtol=1e-15)
    assert bubbly.landscape("core", grid=(5, 4), as_frame=True).shape == (20, 5)


def test_shells_equal_the_cli_and_give_arrays(tmp_path):
    vm = bubbly.relax(bubbly.Shell.caspar_klug(4, 0), "vm", gamma=0.9)
    c = cli("shell", "--ck", "4,0", "--gamma", "0.9")["result"]
    for k in ("energy", "grad_norm", "iterations", "converged", "max_volume_error"):
        close(vm.result[k], c[k], k)
    assert vm.converged and vm.vertices.shape == (2 * 320, 3) and vm.vertices.dtype == np.float64
    assert vm.triangles.dtype == np.int64 and vm.triangles.shape[1] == 3
    assert vm.cell_id.shape == vm.face_type.shape == (vm.triangles.shape[0],)
    assert set(np.unique(vm.face_type)) == {0, 1, 2}
    assert vm.triangles.max() < vm.vertices.shape[0] and vm.cell_id.max() == 161
    assert len(vm.cells) == 162
    bvm = bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", gamma=0.9, refine=1)
    cb = cli("shell", "--model", "bvm", "--ck", "2,0", "--gamma", "0.9", "--refine", "1")["result"]
    close(bvm.energy, cb["energy"])
    assert [l["energy"] for l in bvm.levels] == [l["energy"] for l in cb["levels"]]
    fe = tmp_path / "b.fe"
    bvm.write_fe(fe)
    again = bubbly.relax(bubbly.Shell.from_fe(fe), "bvm", gamma=0.9)
    close(again.energy, bvm.energy)
    bubbly.write_vtp(vm, tmp_path / "s.vtp")
    assert (tmp_path / "s.vtp").read_text().count('Name="cell_id"') == 1


def test_a_scutoid_shell_reads_back_through_fe_and_vtp(tmp_path):
    # Scutoid splits make a complex that is no VM shell: it starts at its mesh, without a VM start.
    s = bubbly.relax(bubbly.Shell.random(40, 3), "bvm", gamma=0.9, refine=0, topology="scutoid")
    assert s.converged
    for name, write, read in (("s.fe", s.write_fe, bubbly.Shell.from_fe),
                              ("s.vtp", s.write_vtp, bubbly.Shell.from_vtp)):
        write(tmp_path / name)
        again = bubbly.relax(read(tmp_path / name), "bvm", gamma=0.9, topology="scutoid")
        assert again.energy == s.energy and again.levels[0]["iterations"] == 0, name
        assert again.result["vm_energy"] is None


def test_progress_and_unconverged_runs():
    seen = []
    r = bubbly.relax(bubbly.Shell.caspar_klug(3, 0), "vm", progress=lambda *a: seen.append(a),
                     progress_every=1)
    assert r.converged and seen and seen[0][0] == -1
    with pytest.warns(bubbly.NotConverged):
        r = bubbly.relax(bubbly.Shell.caspar_klug(3, 0), "vm", max_iter=5)
    assert r.converged is False
    with pytest.raises(bubbly.NotConvergedError):
        bubbly.relax(bubbly.Shell.caspar_klug(3, 0), "vm", max_iter=5, on_unconverged="raise")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bubbly.relax(bubbly.Shell.caspar_klug(3, 0), "vm", max_iter=5, on_unconverged="ignore")


@pytest.mark.parametrize("call", [
    lambda: bubbly.tip(gamma=-1),
    lambda: bubbly.tip(gamma=float("nan")),
    lambda: bubbly.tip(n=6),
    lambda: bubbly.tip(gamma="high"),
    lambda: bubbly.tip(k_ico="sideways"),
    lambda: bubbly.screened(gamma_defect=0),
    lambda: bubbly.core(half_angle_deg=95, a=0.1),
    lambda: bubbly.critical(5, 0.9, np.array([[1.0, 2.0]])),
    lambda: bubbly.landscape("tip", half_angle_deg=np.array([0, 1, 5])),
    lambda: bubbly.landscape("tip", grid=(5000, 5000)),
    lambda: bubbly.relax(bubbly.Shell.caspar_klug(0, 0)),
    lambda: bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "vm", refine=1),
    lambda: bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "xm"),
    lambda: bubbly.relax(bubbly.Shell.from_fe("/nonexistent.fe")),
])
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError) as e:
        call()
    assert "\n" not in str(e.value).strip()


def test_cli_message_is_the_python_message():
    p = subprocess.run([BIN, "tip", "--gamma", "1e308"], capture_output=True, text=True)
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        bubbly.tip(gamma=1e308)
    assert str(e.value) in p.stderr


@pytest.mark.parametrize("call, words", [
    (lambda: bubbly.tip_vm(gamma=float("nan")), ["--gamma"]),
    (lambda: bubbly.tip(n=5.5), ["--n", "5.5"]),
    (lambda: bubbly.landscape("tipp"), ["--scene", "tipp", "tip"]),
    (lambda: bubbly.Shell.caspar_klug(-1, 0), ["--ck", "-1,0"]),
    (lambda: bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", tangential="sideways"),
     ["--tangential", "average-all"]),
    (lambda: bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", bending=5, bending_scheme="zigzag"),
     ["--bending-scheme", "star-perp"]),
    (lambda: bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", resume=True),
     ["--resume", "--checkpoint"]),
])
def test_errors_name_the_argument_before_any_serialisation(call, words):
    """Checked in Python (JSON cannot carry NaN), with the CLI's wording: the flag is named."""
    with pytest.raises(ValueError) as e:
        call()
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    assert "line 1 column" not in str(e.value)


def test_cli_and_python_refuse_a_range_alike():
    p = subprocess.run([BIN, "shell", "--ck=-1,0"], capture_output=True, text=True)
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        bubbly.Shell.caspar_klug(-1, 0)
    assert str(e.value) in p.stderr


def test_a_file_shell_is_read_at_once(tmp_path):
    with pytest.raises(ValueError) as e:
        bubbly.Shell.from_fe(tmp_path / "nofile.fe")
    assert "nofile.fe" in str(e.value) and "--from-fe" in str(e.value)
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    with pytest.raises(ValueError):
        bubbly.Shell.from_json(bad)


def test_cell_attributes_equal_the_cli(tmp_path):
    attrs = tmp_path / "a.csv"
    attrs.write_text("cell,gamma_a,kappa_if,flat\n0,0.8,,true\n5,,0.01,\n")
    # Free level-0 fans: with bending the default averages them too, which does not converge one
    # flat pentagon among curved cells (docs/shells.md, "Bending by continuation").
    args = ("shell", "--model", "bvm", "--ck", "2,0", "--refine", "0", "--tangential", "average-all")
    c = cli(*args, "--cell-attributes", str(attrs))["result"]
    r = bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", refine=0, cell_attributes=attrs,
                     tangential="average-all")
    close(r.energy, c["energy"])
    assert r.energy != cli(*args)["result"]["energy"]
    # A cell list as the CLI's text or as a Python list.
    c = cli(*args, "--flat", "0,7,12")["result"]
    for cells in ("0,7,12", [0, 7, 12]):
        r = bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", refine=0, flat=cells)
        close(r.energy, c["energy"])
    attrs.write_text("cell,gamma_a\n0,0.8\n1,fast\n")
    with pytest.raises(ValueError) as e:
        bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "vm", cell_attributes=attrs)
    for w in ("--cell-attributes", "a.csv:3:", "column gamma_a"):
        assert w in str(e.value), (w, str(e.value))


def test_repr_and_to_dict_of_every_result():
    c = bubbly.critical(5, 0.9, np.linspace(4, 6, 3))
    assert "gamma_defect_crit" in repr(c)
    d = c.to_dict()
    assert isinstance(d["gamma_defect_crit"], list) and len(d["gamma_defect_crit"]) == 3
    json.dumps(d)
    none = bubbly.critical(5, 10.0, 5.0)
    assert none.gamma_defect_crit is None and "survives" in none.why
    for r in (bubbly.tip(gamma=0.9), bubbly.tip_vm(), bubbly.screened(),
              bubbly.core(half_angle_deg=10, a=0.4), bubbly.landscape("tip", grid=(3, 3)).report):
        repr(r)
        json.dumps(r.to_dict())
    r = bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "vm")
    repr(r.result)
    json.dumps(r.result.to_dict())


def test_progress_is_called_by_every_minimiser():
    for model, kw in (("vm", {}), ("bvm", {"refine": 0}), ("bvm", {"refine": 1}),
                      ("bvm", {"refine": 1, "tangential": "average", "collapses": False})):
        seen = []
        bubbly.relax(bubbly.Shell.caspar_klug(2, 0), model, gamma=0.9,
                     progress=lambda *a: seen.append(a), **kw)
        levels = {s[0] for s in seen}
        want = {-1} if model == "vm" else {-1, *range(kw["refine"] + 1)}
        assert levels == want, (model, kw, levels)


def test_relax_takes_the_cli_options(tmp_path):
    ck = tmp_path / "run.ckpt"
    a = bubbly.relax(bubbly.Shell.caspar_klug(1, 1), "bvm", gamma=0.6, refine=1,
                     topology="t1", tangential="average-all", collapses=True, checkpoint=ck)
    assert ck.is_file()
    b = bubbly.relax(bubbly.Shell.caspar_klug(1, 1), "bvm", gamma=0.6, refine=1,
                     topology="t1", tangential="average-all", collapses=True, checkpoint=ck,
                     resume=True)
    close(a.energy, b.energy)
    c = cli("shell", "--model", "bvm", "--ck", "1,1", "--gamma", "0.6", "--refine", "1",
            "--topology", "t1", "--quiet")["result"]
    close(a.energy, c["energy"])
    cells = a.cells
    assert "half_angle_deg" in cells and "half_angle" not in cells


def test_relax_takes_every_shell_option_by_its_flag_name():
    """The keywords are the library's shell options, so the newer ones need no Python edit."""
    assert {"flat", "flat_below", "shared_face", "bending_cells", "bending_ramp", "bending_scheme",
            "remesh", "collapse_check_every"} <= set(bubbly.relax_options())
    args = ("shell", "--model", "bvm", "--ck", "2,0", "--refine", "0")
    c = cli(*args, "--flat", "hexagons")["result"]
    r = bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", refine=0, flat="hexagons")
    close(r.energy, c["energy"])
    assert r.energy != cli(*args)["result"]["energy"]


def test_an_unknown_keyword_or_value_is_named():
    with pytest.raises(TypeError) as e:
        bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", flatt="hexagons")
    msg = str(e.value)
    assert "'flatt'" in msg and "did you mean 'flat'" in msg and "\n" not in msg, msg
    with pytest.raises(TypeError):
        bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", ck=[3, 0])
    with pytest.raises(ValueError) as e:
        bubbly.relax(bubbly.Shell.caspar_klug(2, 0), "bvm", shared_face="wavy")
    msg = str(e.value)
    assert "--shared-face" in msg and "'wavy'" in msg and "curved" in msg, msg
    assert "\n" not in msg and "line 1 column" not in msg, msg
