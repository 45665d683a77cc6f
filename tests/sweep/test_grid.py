"""``--grid`` axes: lists, ranges, log ranges, their override texts, errors naming the valid forms."""

from __future__ import annotations

import pytest

from fsm_balance.config.yaml_io import parse_yaml, to_plain
from fsm_balance.errors import ConfigError
from fsm_balance.sweep.grid import cross, number_text, overrides_of, parse_grid


def test_list_keeps_each_item_verbatim_and_parses_it_as_yaml() -> None:
    axis = parse_grid("states.Compliant.W={force: 0.5, moment: 0.8},{force: 0},[1, 2]")
    assert [lv.overrides for lv in axis.levels] == [("states.Compliant.W={force: 0.5, moment: 0.8}",),
                                                   ("states.Compliant.W={force: 0}",), ("states.Compliant.W=[1, 2]",)]
    assert axis.levels[0].value == {"force": 0.5, "moment": 0.8} and axis.levels[2].value == [1, 2]
    assert not axis.numeric()
    assert parse_grid("P=2e4,0.5").numeric() and parse_grid("P=2e4,0.5").levels[0].value == 2.0e4


def test_linear_ranges_include_the_end_and_keep_integers() -> None:
    assert [lv.value for lv in parse_grid("n=1:7:2").levels] == [1, 3, 5, 7]
    assert [lv.label for lv in parse_grid("n=1:7:2").levels] == ["1", "3", "5", "7"]
    values = [lv.value for lv in parse_grid("P=0.1:0.5:0.1").levels]
    assert values == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert [lv.value for lv in parse_grid("P=0:1:0.3").levels] == [0.0, 0.3, 0.6, 0.9]


def test_log_ranges_span_the_bounds_with_n_values() -> None:
    axis = parse_grid("states.Compliant.model.Ktp=log:100:3000:8")
    values = [lv.value for lv in axis.levels]
    assert axis.log and len(values) == 8 and values[0] == 100.0 and values[-1] == 3000.0
    assert all(b / a == pytest.approx((3000 / 100) ** (1 / 7), rel=1e-3) for a, b in zip(values, values[1:]))


def test_override_texts_read_back_as_the_same_numbers() -> None:
    for v in (1e16, 0.1 + 0.2, 2.5e-7, 3, 1e6):
        assert to_plain(parse_yaml(number_text(v), "t")) == v
    for axis in (parse_grid("k=log:1e-3:1e7:9"), parse_grid("k=0:1:0.25")):
        for lv in axis.levels:
            (text,) = lv.overrides
            assert to_plain(parse_yaml(text.split("=", 1)[1], "t")) == lv.value


@pytest.mark.parametrize("bad", ["P", "P=", "=1,2", "a..b=1", "P=1:2", "P=2:1:0.5", "P=0:1:0", "P=a:b:c",
                                 "P=log:0:10:3", "P=log:1:10:2.5", "P=log:1:10", "P=1,,2", "P=1:inf:1"])
def test_errors_name_the_valid_forms(bad: str) -> None:
    with pytest.raises(ConfigError, match="--grid") as info:
        parse_grid(bad)
    assert "lo:hi:step" in str(info.value) and "log:lo:hi:n" in str(info.value) and "V1,V2" in str(info.value)


def test_axes_cross_first_axis_slowest() -> None:
    points = cross([parse_grid("a=1,2"), parse_grid("b=x,y,z")])
    assert [overrides_of(p) for p in points][:4] == [("a=1", "b=x"), ("a=1", "b=y"), ("a=1", "b=z"), ("a=2", "b=x")]
    assert len(points) == 6
