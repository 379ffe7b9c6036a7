"""The export stage's target: the C compiled into an image whose symbols fill the A2L."""

from __future__ import annotations

import re
import shutil

import pytest

from surrogate.errors import InputError
from surrogate.export import elf_addresses
from surrogate.optimise import OptimiseConfig, demo_fits
from surrogate.optimise.config import GridConfig
from surrogate.stages import ExportOptions, optimise_fits, write_exports

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 50.0, 100.0)))


@pytest.fixture(scope="module")
def table():
    return optimise_fits(demo_fits(), CFG)


def _a2l_addresses(text: str) -> dict[str, int]:
    """Symbol -> address of every AXIS_PTS and CHARACTERISTIC of an A2L."""
    return {m.group(1): int(m.group(2), 16) for m in re.finditer(
        r"/begin (?:AXIS_PTS|CHARACTERISTIC) (\w+) \"[^\"]*\" (?:MAP )?(0x[0-9A-F]+)", text)}


@pytest.mark.parametrize("target", ["cortex-m4", "cortex-m0", "host"])
def test_target_builds_an_image_and_fills_the_a2l_from_it(table, tmp_path, target):
    assert shutil.which("arm-none-eabi-gcc") and shutil.which("gcc")
    opts = ExportOptions(formats=("c", "cint", "a2l"), prefix="ecu", target=target)
    paths = write_exports(table, tmp_path, opts)
    image = tmp_path / ("ecu_host.so" if target == "host" else f"ecu_{target}.elf")
    assert paths[-1] == image and image.read_bytes()[:4] == b"\x7fELF"
    syms = elf_addresses(image)
    got = _a2l_addresses((tmp_path / "ecu_table.a2l").read_text())
    assert {"ecu_cav_table", "ecu_int_cav", "ecu_vc_bp"} <= set(got)
    assert {k: syms[k].address for k in got} == got
    assert len(set(got.values())) == len(got) and min(got.values()) > 0


def test_without_a_target_no_image_and_addresses_zero(table, tmp_path):
    paths = write_exports(table, tmp_path, ExportOptions(formats=("c", "a2l")))
    assert not [p for p in paths if p.suffix in (".elf", ".so")]
    assert set(_a2l_addresses((tmp_path / "crossing_table.a2l").read_text()).values()) == {0}


def test_target_only_with_the_integer_c_describes_its_maps(table, tmp_path):
    write_exports(table, tmp_path, ExportOptions(formats=("cint", "a2l"), target="cortex-m0"))
    got = _a2l_addresses((tmp_path / "crossing_table.a2l").read_text())
    assert got and all(k.startswith("crossing_int_") for k in got)
    assert all(v > 0 for v in got.values())


def test_target_without_c_elf_with_target_and_unknown_target_are_refused(table, tmp_path):
    with pytest.raises(InputError, match="hold neither c nor cint; add c or cint"):
        write_exports(table, tmp_path / "a", ExportOptions(formats=("json",), target="host"))
    with pytest.raises(InputError, match="pass one of them"):
        write_exports(table, tmp_path / "b", ExportOptions(formats=("c", "a2l"),
                                                           target="host"), elf="fw.elf")
    with pytest.raises(InputError, match=r"target must be one of host, cortex-m4, cortex-m0, "
                                         r"got 'avr'; pick one or leave target out"):
        ExportOptions(target="avr")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_missing_compiler_is_one_line_and_writes_nothing(table, tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(InputError) as e:
        write_exports(table, tmp_path / "o", ExportOptions(formats=("c",), target="cortex-m4"))
    msg = str(e.value)
    assert "\n" not in msg and "'cortex-m4'" in msg and "arm-none-eabi-gcc" in msg
    assert "leave the target out" in msg
    assert not (tmp_path / "o").exists()


def test_a_study_names_its_target(tmp_path):
    from pathlib import Path

    from surrogate.pipeline.study import load_study

    golden = Path(__file__).parents[1] / "pipeline" / "golden" / "study.toml"
    text = golden.read_text().replace('[export]\n', '[export]\ntarget = "cortex-m4"\n')
    text = text.replace('run_dir = "runs/golden"', f'run_dir = "{tmp_path / "run"}"')
    design = Path(__file__).parents[2] / "studies" / "designs" / "quick.toml"
    text = text.replace('"designs/quick.toml"', f'"{design}"')
    (tmp_path / "s.toml").write_text(text)
    assert load_study(tmp_path / "s.toml").export.target == "cortex-m4"
    (tmp_path / "d.toml").write_text(text.replace('target = "cortex-m4"\n', ""))
    assert load_study(tmp_path / "d.toml").export.target is None  # the default: no build
