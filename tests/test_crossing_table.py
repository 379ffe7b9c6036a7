"""The crossing table: limits in its metadata, one breakpoint rule, policy codes, fallbacks."""

import numpy as np
import pandas as pd
import pytest

from surrogate.crossing_table import (
    MOTOR_TORQUE_LIMIT_NM,
    POLICY_CODES,
    POLICY_CONSTANT,
    POLICY_HOLD,
    CrossingTable,
    check_breakpoints,
    check_table,
    fallbacks,
    policy_codes,
    policy_fallback,
    provenance,
    read_table,
    table_limits,
)
from surrogate.errors import InputError
from surrogate.paper import CAV_MAX_NS_MM, CAV_MIN_NS_MM

VC = np.array([3.0, 6.0, 9.0])
HO = np.array([0.02, 0.04])


def small_table(cav=1.0, tau=0.5, meta=None, policy=None) -> CrossingTable:
    n = VC.size * HO.size
    frame = pd.DataFrame({"vc_m_s": np.repeat(VC, HO.size), "ho_m": np.tile(HO, VC.size),
                          "cav_ns_mm": np.full(n, cav, float), "tau_nm": np.full(n, tau, float),
                          "feasible": True})
    if policy is not None:
        frame["torque_policy"] = policy
    return CrossingTable(frame, VC.copy(), HO.copy(), {} if meta is None else meta)


LIMITS = {"cav_ns_mm": [1.0, 2.0], "tau_nm": [0.0, 3.0]}


def test_a_table_without_config_is_checked_against_its_limits():
    check_table(small_table(cav=1.5, tau=2.5, meta={"limits": LIMITS}))
    # 2.5 N m is above the default motor limit, inside the table's own limits
    with pytest.raises(InputError, match="motor limit"):
        check_table(small_table(tau=2.5))


@pytest.mark.parametrize("column,value,word", [
    ("cav_ns_mm", 0.5, "damper range"), ("cav_ns_mm", 2.5, "damper range"),
    ("tau_nm", 3.5, "motor limit"), ("tau_nm", -0.1, "motor limit"),
], ids=["cav-low", "cav-high", "tau-high", "tau-negative"])
def test_values_outside_the_limits_are_refused(column, value, word):
    table = small_table(meta={"limits": LIMITS})
    table.frame.loc[3, column] = value
    with pytest.raises(InputError, match=rf"{column} = {value:g} \(row 3\) is outside .*{word}"):
        check_table(table)


def test_limits_win_over_config_and_config_over_defaults():
    cfg = {"damper": {"cav_min_ns_mm": 0.5, "cav_max_ns_mm": 4.0},
           "torque": {"motor_limit_nm": 2.0}}
    assert table_limits({"config": cfg, "limits": LIMITS}) == {
        "cav_ns_mm": (1.0, 2.0), "tau_nm": (0.0, 3.0)}
    assert table_limits({"config": cfg}) == {"cav_ns_mm": (0.5, 4.0), "tau_nm": (0.0, 2.0)}
    assert table_limits({}) == {"cav_ns_mm": (CAV_MIN_NS_MM, CAV_MAX_NS_MM),
                                "tau_nm": (0.0, MOTOR_TORQUE_LIMIT_NM)}


@pytest.mark.parametrize("limits", [
    [1, 2], {"cav_ns_mm": [1.0, 2.0]}, {"cav_ns_mm": [2.0, 1.0], "tau_nm": [0, 1]},
    {"cav_ns_mm": [1.0, float("nan")], "tau_nm": [0, 1]}, {"cav_ns_mm": "1-2", "tau_nm": [0, 1]},
], ids=["list", "no-tau", "reversed", "nan", "text"])
def test_bad_limits_are_a_one_line_error(limits):
    with pytest.raises(InputError, match="limits") as exc:
        check_table(small_table(meta={"limits": limits}))
    assert "\n" not in str(exc.value)


def test_the_optimiser_writes_the_limits_of_its_config(tmp_path):
    from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
    from surrogate.optimise.config import DamperConfig, GridConfig

    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0), ho_pct_wr=(25.0, 100.0)),
                         damper=DamperConfig(cav_min_ns_mm=0.8, cav_max_ns_mm=3.2))
    path, _ = optimise_table(demo_fits(), cfg).to_csv(tmp_path / "t.csv")
    back = read_table(path)
    assert back.meta["limits"] == {"cav_ns_mm": [0.8, 3.2], "tau_nm": [0.0, 1.2]}
    assert table_limits(back.meta) == table_limits({"config": back.meta["config"]})


def test_one_motor_limit_for_the_optimiser_and_the_simulator():
    from surrogate.optimise.config import TorqueConfig
    from surrogate.sim.config import DriveConfig

    assert TorqueConfig().motor_limit_nm == DriveConfig().motor_torque_limit_nm \
        == MOTOR_TORQUE_LIMIT_NM


BAD_AXES = {
    "one": ([3.0], "at least 2 breakpoints"),
    "zero": ([0.0, 3.0], "must be positive"),
    "negative": ([-3.0, 3.0], "must be positive"),
    "nan": ([3.0, float("nan")], "must be finite"),
    "duplicate": ([3.0, 3.0, 6.0], "strictly increasing"),
    "decreasing": ([6.0, 3.0], "strictly increasing"),
    "too-many": (list(1.0 + 0.01 * np.arange(1001)), "1001 breakpoints, more than the 1000"),
}


@pytest.mark.parametrize("values,rule", BAD_AXES.values(), ids=BAD_AXES.keys())
def test_one_breakpoint_rule_for_the_grid_config_the_reader_and_the_check(values, rule,
                                                                          tmp_path):
    from surrogate.optimise.config import GridConfig

    with pytest.raises(InputError, match=rule):
        check_breakpoints(values, "axis")
    with pytest.raises(InputError, match=f"grid.vc_m_s .*{rule}"):
        GridConfig(vc_m_s=tuple(values))
    table = small_table()
    table.vc_m_s = np.asarray(values, float)
    with pytest.raises(InputError, match=rule):
        check_table(table)
    # the reader takes a column's sorted distinct values (no order to break) and refuses a
    # non-finite cell before it looks at the breakpoints
    if rule not in ("strictly increasing", "must be finite"):
        rows = "".join(f"{v:.17g},0.02,1,0.5\n{v:.17g},0.04,1,0.5\n" for v in values)
        (tmp_path / "t.csv").write_text("vc_m_s,ho_m,cav_ns_mm,tau_nm\n" + rows)
        with pytest.raises(InputError, match=f"vc_m_s breakpoints .*{rule}"):
            read_table(tmp_path / "t.csv")


def test_good_breakpoints_pass_everywhere():
    from surrogate.optimise.config import GridConfig

    assert check_breakpoints((3.0, 3.01, 15.0), "axis").tolist() == [3.0, 3.01, 15.0]
    assert GridConfig(vc_m_s=(3.0, 3.01, 15.0)).vc.tolist() == [3.0, 3.01, 15.0]


def test_policy_codes_and_fallbacks():
    assert POLICY_CODES == {POLICY_CONSTANT: 1, POLICY_HOLD: 0}
    plain = small_table()
    assert policy_codes(plain).tolist() == [[1, 1]] * 3 and policy_fallback(plain) == 0
    mixed = small_table(policy=[POLICY_HOLD, POLICY_CONSTANT] * 3,
                        meta={"fallback": {"torque_policy": POLICY_CONSTANT, "cav_ns_mm": 6.4,
                                           "tau_nm": 0.2}})
    assert policy_codes(mixed).tolist() == [[0, 1]] * 3 and policy_fallback(mixed) == 1
    assert fallbacks(mixed) == (6.4, 0.2)
    assert fallbacks(plain) == (1.0, 0.0)  # no fallback in the metadata: the highest c_AV
    with pytest.raises(InputError, match="allowed: constant, hold-speed"):
        policy_codes(small_table(policy="coast"))


def test_provenance_is_identifiers_only():
    prov = provenance(small_table(meta={"method": "knee"}))
    assert prov["method"] == "knee" and prov["fits_sha256"] == "unknown"
    assert len(prov["table_sha256"]) == 64
    with pytest.raises(InputError, match="method must be 1-80 letters"):
        provenance(small_table(meta={"method": "*/ x"}))


@pytest.mark.parametrize("data,why", [
    (b"\xff\xfe" + "vc_m_s".encode("utf-16-le"), "is not UTF-8"),
    (b"vc_m_s,ho_m,cav_ns_mm,tau_nm\n3,0.02,\x00,0.5\n", "NUL bytes"),
], ids=["utf16", "nul"])
def test_a_binary_table_is_refused_in_one_line(tmp_path, data, why):
    path = tmp_path / "t.csv"
    path.write_bytes(data)
    with pytest.raises(InputError, match=f"not a text CSV file .*{why}") as exc:
        read_table(path)
    assert "\n" not in str(exc.value)


def test_line_ends_do_not_change_what_is_read(tmp_path):
    small_table().to_csv(tmp_path / "t.csv")
    lf = read_table(tmp_path / "t.csv")
    (tmp_path / "t.csv").write_bytes((tmp_path / "t.csv").read_bytes().replace(b"\n", b"\r\n"))
    crlf = read_table(tmp_path / "t.csv")
    assert crlf.meta["table_sha256_read"] == lf.meta["table_sha256_read"]
    assert crlf.frame.equals(lf.frame)


def test_a_row_cut_short_is_a_one_line_error(tmp_path):
    from surrogate.crossing_table import read_table
    from surrogate.errors import InputError

    path = tmp_path / "table.csv"
    path.write_text("vc_m_s,ho_m,cav_ns_mm,tau_nm,feasible,torque_policy\n"
                    "3,0.02,1,0,True,hold-speed\n3,0.07,1,0,True,hold-speed\n"
                    "9,0.02,1,0,True,hold-speed\n9,0.07,1,0\n")
    with pytest.raises(InputError, match="torque_policy' has the value 'nan'"):
        read_table(path)
