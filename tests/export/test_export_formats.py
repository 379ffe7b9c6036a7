"""JSON, DCM and CSV exports; the command line of optimise and export."""

import json
import re

import numpy as np
import pytest

from surrogate.cli import main
from surrogate.errors import InputError
from surrogate.export import JSON_SCHEMA_VERSION, export_table, lookup
from surrogate.optimise import demo_fits, read_table


def test_json_has_schema_breakpoints_units_provenance(paper_table, tmp_path):
    export_table(paper_table, tmp_path, ["json"])
    d = json.loads((tmp_path / "crossing_table.json").read_text())
    assert d["schema_version"] == JSON_SCHEMA_VERSION
    assert d["breakpoints"]["vc_m_s"] == paper_table.vc_m_s.tolist()
    assert np.array_equal(np.array(d["arrays"]["cav_ns_mm"]), paper_table.grid("cav_ns_mm"))
    assert d["units"]["cav_ns_mm"] == "N s/mm" and d["units"]["ho_m"] == "m"
    prov = d["provenance"]
    assert prov["fits_sha256"] == demo_fits(torque_factor=True).digest()
    assert re.fullmatch(r"[0-9a-f]{64}", prov["config_sha256"])
    assert re.fullmatch(r"[0-9a-f]{64}", prov["table_sha256"])


def _parse_dcm(text):
    maps, cur, key = {}, None, None
    for line in text.splitlines():
        tok = line.split()
        if not tok or tok[0].startswith("*"):
            continue
        if tok[0] == "KENNFELD":
            cur = {"nx": int(tok[2]), "ny": int(tok[3]), "x": [], "y": [], "w": []}
            maps[tok[1]] = cur
        elif cur is not None and tok[0] == "ST/X":
            cur["x"] += [float(v) for v in tok[1:]]
        elif cur is not None and tok[0] == "ST/Y":
            cur["y"].append(float(tok[1]))
            cur["w"].append([])
        elif cur is not None and tok[0] == "WERT":
            cur["w"][-1] += [float(v) for v in tok[1:]]
        elif tok[0] == "END":
            cur = None
        key = tok[0]
    del key
    return maps


def test_dcm_maps_read_back(paper_table, tmp_path):
    export_table(paper_table, tmp_path, ["dcm"], prefix="xing")
    text = (tmp_path / "xing_table.dcm").read_text()
    assert "KONSERVIERUNG_FORMAT 2.0" in text
    maps = _parse_dcm(text)
    feas = maps["xing_feasible"]
    assert np.array_equal(np.array(feas["w"]).T, paper_table.grid("feasible").astype(int))
    assert 0 < np.sum(feas["w"]) < paper_table.vc_m_s.size * paper_table.ho_m.size
    for name, col in (("xing_cav", "cav_ns_mm"), ("xing_tau", "tau_nm")):
        m = maps[name]
        assert (m["nx"], m["ny"]) == (25, 16)
        assert np.allclose(m["x"], paper_table.vc_m_s)
        assert np.allclose(m["y"], paper_table.ho_m)
        w = np.array(m["w"]).T  # rows X (vc), columns Y (hO)
        assert np.allclose(w, paper_table.grid(col), rtol=1e-8)
    assert text.count("FESTWERT") == 3  # c_AV, tau and torque-policy fallbacks
    pol = maps["xing_policy"]
    assert np.array_equal(np.array(pol["w"]).T, np.ones((25, 16)))  # no policy column: tau


def test_csv_matrices(paper_table, tmp_path):
    export_table(paper_table, tmp_path, ["csv"])
    rows = (tmp_path / "crossing_cav.csv").read_text().strip().splitlines()
    ho = [float(v) for v in rows[0].split(",")[1:]]
    assert np.allclose(ho, paper_table.ho_m)
    z = np.array([[float(v) for v in r.split(",")[1:]] for r in rows[1:]])
    assert np.array_equal(z, paper_table.grid("cav_ns_mm"))


def test_reference_lookup_reproduces_breakpoints(paper_table):
    z = paper_table.grid("cav_ns_mm")
    V, H = np.meshgrid(paper_table.vc_m_s, paper_table.ho_m, indexing="ij")
    assert np.array_equal(lookup(z, paper_table.vc_m_s, paper_table.ho_m, V, H, 6.4), z)


def test_cli_optimise_then_export(tmp_path, capsys):
    fits = tmp_path / "fits.json"
    demo_fits().to_json(fits)
    out = tmp_path / "table.csv"
    assert main(["optimise", str(fits), "--out", str(out), "--vc", "3:15:3",
                 "--ho-pct-wr", "25,50,100", "--method", "asf", "--weights", "1,2,1"]) == 0
    table = read_table(out)
    assert table.grid("cav_ns_mm").shape == (5, 3)
    assert table.meta["config"]["method"]["weights"] == [1.0, 2.0, 1.0]
    assert (tmp_path / "table.meta.json").exists()
    assert main(["export", str(out), "--format", "csv,json", "--format", "c", "--format", "dcm",
                 "--out", str(tmp_path / "x")]) == 0
    names = sorted(p.name for p in (tmp_path / "x").iterdir())
    assert "crossing_table.h" in names and "crossing_table.dcm" in names
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--weights", "1,-2,1"], "--weights must be >= 0"),
        (["--weights", "1,2"], "needs 3"),
        (["--vc", "3,9,6"], "strictly increasing"),
        (["--ho-pct-wr", "10,50"], "within the fitted heights"),
        (["--cav-range", "0.4,abc"], "comma-separated numbers"),
    ],
)
def test_cli_optimise_errors_are_one_line(tmp_path, capsys, argv, match):
    fits = tmp_path / "fits.json"
    demo_fits().to_json(fits)
    out = tmp_path / "t.csv"
    assert main(["optimise", str(fits), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1
    assert not out.exists() and not (tmp_path / "t.meta.json").exists()


def test_cli_missing_fits_and_table(tmp_path, capsys):
    assert main(["optimise", str(tmp_path / "no.json"), "--out", str(tmp_path / "t.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "no.csv"), "--format", "c", "--out",
                 str(tmp_path)]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_cli_export_bad_format_and_bad_table(paper_table, tmp_path, capsys):
    path, _ = paper_table.to_csv(tmp_path / "t.csv")
    assert main(["export", str(path), "--format", "xml", "--out", str(tmp_path / "o")]) == 2
    assert "--format must be one of" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("vc_m_s,ho_m,cav_ns_mm,tau_nm\n3,0.02,nan,0.5\n")
    assert main(["export", str(bad), "--format", "c", "--out", str(tmp_path / "o")]) == 2
    assert "finite" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_non_increasing_table_breakpoints_rejected(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("vc_m_s,ho_m,cav_ns_mm,tau_nm\n3,0.02,1,0.5\n3,0.03,1,0.5\n")
    with pytest.raises(InputError, match="at least 2 breakpoints"):
        read_table(bad)


def test_cli_optimise_with_toml_and_smoothing(tmp_path, capsys):
    fits = tmp_path / "fits.json"
    demo_fits(torque_factor=True).to_json(fits)
    cfg = tmp_path / "opt.toml"
    cfg.write_text('[grid]\nvc_m_s = [3.0, 9.0, 15.0]\nho_m = [0.02, 0.05, 0.0745]\n'
                   '[method]\nname = "lexicographic"\norder = ["pitch_rate_t2_rad_s", '
                   '"delta_ec_j", "cdwo_s"]\n')
    out = tmp_path / "t.csv"
    assert main(["optimise", str(fits), "--out", str(out), "--config", str(cfg),
                 "--smooth-cav-step", "2,2"]) == 0
    table = read_table(out)
    assert table.meta["method"] == "lexicographic"
    assert table.meta["tau_source"] == "optimised"
    assert np.abs(np.diff(table.grid("cav_ns_mm"), axis=0)).max() <= 2 + 1e-6
    assert "smoothing gave up" in capsys.readouterr().out


def test_cli_bad_toml_key(tmp_path, capsys):
    fits = tmp_path / "fits.json"
    demo_fits().to_json(fits)
    cfg = tmp_path / "opt.toml"
    cfg.write_text("[grid]\nvc = [3.0, 9.0]\n")
    assert main(["optimise", str(fits), "--out", str(tmp_path / "t.csv"), "--config",
                 str(cfg)]) == 2
    assert "unknown key 'grid.vc'" in capsys.readouterr().err


def test_export_table_takes_the_folder_before_the_formats(paper_table, tmp_path):
    """``export_table(table, out_dir, formats)``, the order of ``write_exports``."""
    import inspect

    from surrogate.stages import write_exports

    names = list(inspect.signature(export_table).parameters)[:3]
    assert names == ["table", "out_dir", "formats"]
    assert list(inspect.signature(write_exports).parameters)[:2] == names[:2]
    assert [p.name for p in export_table(paper_table, tmp_path, "json")] == \
        ["crossing_table.json"]
    with pytest.raises(InputError, match=r"export_table takes \(table, out_dir, formats\): "
                                         r"out_dir must be a folder path, got list"):
        export_table(paper_table, ["json"], tmp_path / "o")
    assert not (tmp_path / "o").exists()
