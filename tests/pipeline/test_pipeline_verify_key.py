"""The verify stage's key says whether software in the loop found a C compiler, and
``surrogate run`` warns in one line when it did not."""

from __future__ import annotations

import logging
from types import SimpleNamespace

import pytest

from surrogate.pipeline import _stages as runner
from surrogate.pipeline._stages import STAGE_NAMES, STAGES, Context
from surrogate.pipeline.runner import _stage_key
from surrogate.verify import VerifyOptions

VERIFY = STAGES[STAGE_NAMES.index("verify")]


def _ctx(tmp_path, **verify):
    study = SimpleNamespace(verify=VerifyOptions(**verify))
    return Context(study=study, run_dir=tmp_path)


@pytest.fixture
def path_with(tmp_path, monkeypatch):
    """Set the PATH to a directory that holds a ``cc`` or not."""
    monkeypatch.delenv("CC", raising=False)

    def use(compiler: bool):
        d = tmp_path / ("with-cc" if compiler else "no-cc")
        d.mkdir(exist_ok=True)
        if compiler:
            cc = d / "cc"
            cc.write_text("#!/bin/sh\nexit 0\n")
            cc.chmod(0o755)
        monkeypatch.setenv("PATH", str(d))

    return use


def test_the_verify_stage_reruns_when_a_compiler_appears(tmp_path, path_with):
    ctx = _ctx(tmp_path, sil=True)
    path_with(False)
    without, options = _stage_key(VERIFY, ctx), VERIFY.options(ctx)
    assert options["sil_compiler_found"] is False
    path_with(True)
    assert _stage_key(VERIFY, ctx) != without
    assert VERIFY.options(ctx)["sil_compiler_found"] is True


def test_without_sil_the_key_does_not_depend_on_a_compiler(tmp_path, path_with):
    ctx = _ctx(tmp_path, sil=False)
    path_with(False)
    without = _stage_key(VERIFY, ctx)
    path_with(True)
    assert _stage_key(VERIFY, ctx) == without
    assert VERIFY.options(ctx) == VerifyOptions(sil=False).to_dict()


def test_run_warns_in_one_line_when_sil_falls_back_to_python(tmp_path, monkeypatch, caplog):
    import surrogate.stages as stages

    note = "no C compiler found: software in the loop uses the Python lookup"
    monkeypatch.setattr(stages, "verify_closed_loop",
                        lambda *a, **k: SimpleNamespace(notes=[note]))
    with caplog.at_level(logging.WARNING, logger=runner.__name__):
        runner._verify_run(_ctx(tmp_path, sil=True))
    warned = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warned) == 1 and "\n" not in warned[0]
    assert "no C compiler" in warned[0] and "Python lookup" in warned[0]
