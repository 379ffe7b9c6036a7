"""A study is checked completely when it is loaded, before any stage runs."""

import pytest

from surrogate.cli import main
from surrogate.errors import InputError
from surrogate.pipeline import load_study

DESIGN = '[design]\nmethod = "factorial"\n[factors]\nho_wr = [0.25]\nvc_m_s = [3, 6]\n' \
         'cav_ns_mm = [0.4]\n'


def study(tmp_path, extra="", design='"d.toml"', run_dir='"out"'):
    (tmp_path / "d.toml").write_text(DESIGN)
    path = tmp_path / "s.toml"
    path.write_text(f"[study]\nrun_dir = {run_dir}\n\n[doe]\ndesign = {design}\n\n{extra}")
    return path


CASES = [
    ("formats-empty", dict(extra="[export]\nformats = []\n"), "export.formats is empty"),
    ("formats-twice", dict(extra='[export]\nformats = ["c", "c"]\n'), "'c' twice"),
    ("bad-prefix", dict(extra='[export]\nprefix = "9 bad"\n'), "export.prefix"),
    ("prefix-injection", dict(extra='[export]\nprefix = "x */"\n'), "export.prefix"),
    ("trial-cav-empty", dict(extra="[report]\ntrial_cav_ns_mm = []\n"),
     "report.trial_cav_ns_mm is empty"),
    ("run-dir-empty", dict(run_dir='""'), "study.run_dir must name a directory"),
    ("run-dir-blank", dict(run_dir='"  "'), "study.run_dir must name a directory"),
    ("design-not-a-design", dict(design='"s.toml"'), "doe.design"),
    ("design-garbage-csv", dict(design='"g.csv"'), "doe.design"),
]


@pytest.mark.parametrize("kwargs, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_study_is_refused_at_load(tmp_path, kwargs, message):
    (tmp_path / "g.csv").write_text("ho_m,vc_m_s,vc_m_s\n0.02,3,3\n")
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace("*", r"\*")):
        load_study(study(tmp_path, **kwargs))


@pytest.mark.parametrize("kwargs, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_study_runs_no_stage_and_writes_nothing(tmp_path, capsys, monkeypatch, kwargs,
                                                    message):
    (tmp_path / "g.csv").write_text("ho_m,vc_m_s,vc_m_s\n0.02,3,3\n")
    path = study(tmp_path, **kwargs)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_good_study_loads(tmp_path):
    s = load_study(study(tmp_path))
    assert s.export.formats and s.study.run_dir == "out"
