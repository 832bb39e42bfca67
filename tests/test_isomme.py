"""ISO-MME export (oopdrake.isomme), read back with pyisomme 1.1.0's own reader.

pyisomme is a dev/test dependency (``pip install --no-deps -r requirements-compare.txt``); its
package ``__init__`` imports plotting/report modules whose dependencies are not installed, so
the fixture loads ``pyisomme.isomme`` and ``pyisomme.code`` behind a stub package, as
tests/test_injury_pyisomme.py does.  pyisomme's ``Code`` checks the channel codes against its
copy of the ISO/TS 13499 RED B 1.6.2 code table (``channel_codes.xml``).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from xml.etree import ElementTree

import numpy as np
import pandas as pd
import pytest

from oopdrake.isomme import (
    DEFAULT_CHANNEL_MAP,
    DUMMY_CODES,
    DUMMY_DESCRIPTIONS,
    ChannelSpec,
    default_channel_map,
    write_isomme,
)

FS_HZ = 20_000.0
DURATION_S = 0.1
G_MPS2 = 9.80665

#: Deflection channels each dummy logs (oopdrake.occupant.dummies.tables).
DEFLECTIONS = {
    "hiii_3yo": ("sternum",),
    "hiii_6yo": ("sternum",),
    "sid2s": ("rib_upper", "rib_middle", "rib_lower", "abdomen_upper", "abdomen_lower"),
    "human_50m": ("rib4", "rib3", "rib2", "rib1"),
}
#: RED B 1.6.2 "Fine Location 3" descriptions, as pyisomme's code table spells them.
RED_B_DUMMY = {
    "Y6": "Hybrid III 3 year old Dummy (Part 572 P)",
    "Y7": "Hybrid III 6 year old Dummy (Part 572 N)",
    "S2": "SID IIs Dummy",
    "H3": "Hybrid III Mid-Sized Adult Male Dummy",
}
#: Location part (characters 3-10: main location + fine locations 1, 2) and dimension +
#: direction (characters 13-15) of every deflection channel, struck side left.
DEFLECTION_CODES = {
    "sternum": ("CHST0000", "DSX", "VEX"),
    "rib_upper": ("TRRILE01", "DSY", "VEY"),
    "rib_middle": ("TRRILE02", "DSY", "VEY"),
    "rib_lower": ("TRRILE03", "DSY", "VEY"),
    "abdomen_upper": ("ABRILE01", "DSY", "VEY"),
    "abdomen_lower": ("ABRILE02", "DSY", "VEY"),
    **{f"rib{i}": (f"TRRILE0{i}", "DSY", "VEY") for i in range(1, 5)},
}


def _channels(dummy: str) -> pd.DataFrame:
    """20 kHz, 0.1 s: half-sine head pulse, known neck loads, ramp deflections, bag pressure."""
    n = int(round(DURATION_S * FS_HZ)) + 1
    t = np.arange(n) / FS_HZ
    pulse = np.where((t >= 0.02) & (t <= 0.05), np.sin(np.pi * (t - 0.02) / 0.03), 0.0)
    cols: dict[str, np.ndarray] = {"time_s": t}
    cols["head_ax_g"] = 60.0 * pulse
    cols["head_ay_g"] = -25.0 * pulse
    cols["head_az_g"] = 10.0 * pulse**2
    for k, level in enumerate(("upper", "lower")):
        for j, axis in enumerate("xyz"):
            cols[f"{level}_neck_f{axis}_n"] = (k + 1) * (300.0 * j - 400.0) * pulse
            cols[f"{level}_neck_m{axis}_nm"] = (k + 1) * (5.0 * j + 7.5) * np.sin(40 * t + j)
    ramp = np.clip((t - 0.01) / 0.04, 0.0, 1.0)
    for i, ch in enumerate(DEFLECTIONS[dummy]):
        cols[f"{ch}_deflection_m"] = (0.02 + 0.004 * i) * ramp
        cols[f"{ch}_deflection_velocity_mps"] = np.gradient(cols[f"{ch}_deflection_m"], t)
    cols["bag_pressure_pa"] = 101_325.0 + 67_000.0 * np.sin(np.pi * t / DURATION_S)
    cols["bag_volume_m3"] = 3.44e-3 * ramp  # not in the map: skipped
    cols["panel_0_travel_m"] = np.full(n, np.nan)  # not in the map: its NaN does not matter
    return pd.DataFrame(cols)


def _expected(dummy: str) -> dict[str, tuple[str, str, float]]:
    """column -> (code, unit, scale) written for ``dummy`` by the default map, struck left."""
    c = DUMMY_CODES[dummy]
    out: dict[str, tuple[str, str, float]] = {}
    for axis in "xyz":
        out[f"head_a{axis}_g"] = (f"11HEAD0000{c}AC{axis.upper()}0", "g", 1.0)
    for level, fine in (("upper", "UP"), ("lower", "LO")):
        for axis in "xyz":
            a = axis.upper()
            out[f"{level}_neck_f{axis}_n"] = (f"11NECK{fine}00{c}FO{a}0", "N", 1.0)
            out[f"{level}_neck_m{axis}_nm"] = (f"11NECK{fine}00{c}MO{a}0", "Nm", 1.0)
    for ch in DEFLECTIONS[dummy]:
        loc, ds, ve = DEFLECTION_CODES[ch]
        sign = -1.0 if ch == "sternum" else 1.0  # J211: sternum rearward = -X, left rib = +Y
        out[f"{ch}_deflection_m"] = (f"11{loc}{c}{ds}0", "mm", 1000.0 * sign)
        out[f"{ch}_deflection_velocity_mps"] = (f"11{loc}{c}{ve}0", "m/s", sign)
    out["bag_pressure_pa"] = ("11AIRB0000ASPR00", "kPa", 1e-3)
    return out


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def test_every_dummy_code_is_in_the_red_b_code_list() -> None:
    """Each registry dummy's ISO code (``iso_code`` in its table) is a RED B dummy code whose
    description is the one we write to the .mme and names the dummy's age where its title has
    one, read from the code list pyisomme ships (an independent copy of ISO/TS 13499 RED B): a
    mistyped code, or the 3yo and 6yo codes swapped (Y6/Y7), fails here."""
    from oopdrake.occupant.dummies.tables import TABLES

    spec = importlib.util.find_spec("pyisomme")
    assert spec is not None and spec.submodule_search_locations
    xml = Path(next(iter(spec.submodule_search_locations))) / "channel_codes.xml"
    red_b = {c.get("code"): c.get("description")
             for c in ElementTree.parse(xml).getroot().iter("Channel")}
    assert len(set(DUMMY_CODES.values())) == len(DUMMY_CODES) == len(TABLES)
    for name, code in DUMMY_CODES.items():
        description = red_b.get(f"??????????{code}????")
        assert description == DUMMY_DESCRIPTIONS[code], name
        words = set(description.lower().replace("-", " ").split())
        ages = {w for w in TABLES[name].title.lower().replace("-", " ").split() if w.isdigit()}
        assert ages <= words, (name, code, description)


@pytest.mark.parametrize("dummy", sorted(DUMMY_CODES))
def test_round_trip_through_pyisomme(
    piso: SimpleNamespace, tmp_path: Path, dummy: str
) -> None:
    df = _channels(dummy)
    out = write_isomme(tmp_path / "iso", f"OOP_{dummy}", df, dummy)
    assert out == tmp_path / "iso"
    assert sorted(_files(out)) == sorted(
        [f"OOP_{dummy}.mme", f"Channel/OOP_{dummy}.chn"]
        + [f"Channel/OOP_{dummy}.{i:03d}" for i in range(1, len(_expected(dummy)) + 1)]
    )

    iso = piso.Isomme().read(out)
    assert iso.test_number == f"OOP_{dummy}"
    assert iso.test_info.get("Data format edition number") == 1.6
    assert iso.test_info.get("Laboratory test ref. number") == f"OOP_{dummy}"
    assert iso.channel_info.get("Number of channels") == len(_expected(dummy))

    expected = _expected(dummy)
    code_of = {str(ch.code): ch for ch in iso.channels}
    assert len(code_of) == len(iso.channels) == len(expected)  # unknown columns skipped
    t = df["time_s"].to_numpy()
    dummy_code = DUMMY_CODES[dummy]
    for column, (code, unit, scale) in expected.items():
        ch = code_of[code]
        c = piso.Code(code)
        assert len(code) == 16 and c.is_valid(), code
        info = c.get_info()
        assert info["Filter Class"] == "Unfiltered"
        if column == "bag_pressure_pa":
            assert (c.main_location, c.fine_location_3, c.physical_dimension) == (
                "AIRB", "AS", "PR"
            )
            assert info["Fine Location 3"] == "Side Airbag"
        else:
            assert c.fine_location_3 == dummy_code
            assert info["Fine Location 3"] == RED_B_DUMMY[dummy_code]
            assert c.direction == code[14] and c.direction in "XYZ"
        # header fields
        assert ch.info.get("Channel code") == code
        assert ch.info.get("Unit") == unit
        assert ch.info.get("Laboratory channel code") == column
        assert ch.info.get("Name of the channel")
        assert ch.info.get("Dimension") == code[12:14]
        assert ch.info.get("Direction") == (None if code[14] == "0" else code[14])  # NOVALUE
        assert ch.info.get("Reference channel") == "implicit"
        assert ch.info.get("Number of samples") == len(t) == 2001
        assert ch.info.get("Sampling interval") == pytest.approx(1 / FS_HZ, rel=1e-12)
        assert ch.info.get("Time of first sample") == 0.0
        assert not any(  # pyisomme assumed nothing about the time axis
            str(v).startswith("Normalization") for v in ch.info.get_all("Comments")
        )
        # time axis and values
        np.testing.assert_allclose(ch.data.index.to_numpy(), t, rtol=0, atol=1e-12)
        want = scale * df[column].to_numpy()
        got = ch.get_data()
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))
        assert ch.info.get("First global maximum value") == pytest.approx(np.max(want), rel=1e-9)
        assert ch.info.get("Time of maximum value") == pytest.approx(t[np.argmax(got)], abs=1e-12)
        assert ch.info.get("First global minimum value") == np.min(got)

    # unit conversion back to SI via pyisomme's units (m -> mm, Pa -> kPa, g)
    for ch_name in DEFLECTIONS[dummy]:
        code, _, scale = expected[f"{ch_name}_deflection_m"]
        back = code_of[code].get_data(unit="m")
        np.testing.assert_allclose(
            back, np.sign(scale) * df[f"{ch_name}_deflection_m"], rtol=1e-9, atol=1e-13
        )
    np.testing.assert_allclose(
        code_of["11AIRB0000ASPR00"].get_data(unit="Pa"), df["bag_pressure_pa"], rtol=1e-9
    )
    head_x = code_of[f"11HEAD0000{dummy_code}ACX0"].get_data(unit="m/s^2")
    np.testing.assert_allclose(head_x, G_MPS2 * df["head_ax_g"], rtol=1e-9, atol=1e-7)


def test_deflection_signs_follow_j211(tmp_path: Path) -> None:
    df = _channels("sid2s")
    right = default_channel_map(struck_side="right")
    assert right["rib_upper_deflection_m"].code == "11TRRIRI01??DSY0"
    assert right["rib_upper_deflection_m"].scale == -1000.0
    assert DEFAULT_CHANNEL_MAP["rib_upper_deflection_m"].scale == 1000.0
    assert DEFAULT_CHANNEL_MAP["sternum_deflection_m"].scale == -1000.0
    out = write_isomme(tmp_path / "r", "right", df, "S2", channel_map=right)
    text = (out / "Channel" / "right.chn").read_text("latin-1")
    assert "11TRRIRI01S2DSY0" in text and "TRRILE" not in text
    rear = default_channel_map(test_object="1", position="4")
    assert rear["head_ax_g"].code == "14HEAD0000??ACX0"


def test_files_are_ascii_crlf_and_deterministic(tmp_path: Path) -> None:
    df = _channels("hiii_6yo")
    meta = {"Laboratory name": "oopdrake CI", "Timestamp": "2024-05-01 12:00:00", "Comments": "x"}
    a = _files(write_isomme(tmp_path / "a", "T1", df, "hiii_6yo", metadata=meta))
    b = _files(write_isomme(tmp_path / "b", "T1", df, "Y7", metadata=meta))
    assert a == b
    for name, data in a.items():
        data.decode("ascii")
        assert data.endswith(b"\r\n") and b"\n" not in data.replace(b"\r\n", b""), name
        assert b"-0.000000000E+00" not in data
    mme = a["T1.mme"].decode("ascii").splitlines()
    assert "Laboratory name             :oopdrake CI" in mme
    assert "Timestamp                   :2024-05-01 12:00:00" in mme
    assert mme.count("Timestamp                   :2024-05-01 12:00:00") == 1
    assert "Comments                    :x" in mme
    assert sum(line.startswith("Comments") for line in mme) == 3


def test_rewrite_replaces_the_folder_atomically(tmp_path: Path) -> None:
    out = tmp_path / "iso"
    write_isomme(out, "T", _channels("sid2s"), "sid2s")
    n_sid = len(list((out / "Channel").iterdir()))
    write_isomme(out, "T", _channels("hiii_3yo"), "hiii_3yo")
    files = _files(out)
    assert len(files) - 1 < n_sid  # the stale .0NN files of the longer export are gone
    assert sorted(p.name for p in tmp_path.iterdir()) == ["iso"]  # no temporary folders left
    other = tmp_path / "not_iso"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    with pytest.raises(ValueError, match="no .mme"):
        write_isomme(other, "T", _channels("sid2s"), "sid2s")
    assert (other / "keep.txt").exists()


def test_custom_map_and_unknown_columns(piso: SimpleNamespace, tmp_path: Path) -> None:
    df = _channels("hiii_3yo")
    custom = {
        "bag_volume_m3": ChannelSpec("11AIRB0000ASVU00", "m*m*m", 1.0, "Bag volume"),
        "head_ax_g": ChannelSpec("11HEAD0000??ACXP", "m/s^2", G_MPS2),
        "no_such_column": ChannelSpec("11HEAD0000??ACYP", "g"),
    }
    out = write_isomme(tmp_path / "c", "C", df, "Y6", channel_map=custom)
    iso = piso.Isomme().read(out)
    assert [str(c.code) for c in iso.channels] == ["11AIRB0000ASVU00", "11HEAD0000Y6ACXP"]
    assert iso.channels[1].info.get("Unit") == "m/s^2"
    np.testing.assert_allclose(iso.channels[1].get_data() / G_MPS2, df["head_ax_g"], rtol=1e-9,
                               atol=1e-9)


def _bad_time(df: pd.DataFrame) -> pd.DataFrame:
    t = df["time_s"].to_numpy().copy()
    t[100:] += 0.5 / FS_HZ
    return df.assign(time_s=t)


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda df: df.drop(columns="time_s"), "'time_s' is missing"),
        (_bad_time, "'time_s' is not uniformly sampled"),
        (lambda df: df.assign(time_s=df["time_s"].where(df.index != 5)), "'time_s'.*NaN"),
        (lambda df: df.iloc[:1], "'time_s' has 1 sample"),
        (lambda df: df.assign(time_s=df["time_s"][::-1].to_numpy()), "'time_s' is not increasing"),
        (
            lambda df: df.assign(upper_neck_fz_n=df["upper_neck_fz_n"].where(df.index != 7)),
            "'upper_neck_fz_n' has 1 NaN",
        ),
        (
            lambda df: df.assign(bag_pressure_pa=np.where(df.index == 3, np.inf, 1e5)),
            "'bag_pressure_pa'",
        ),
        (lambda df: df.assign(head_ax_g="x"), "'head_ax_g' is not numeric"),
        (lambda df: df[["time_s", "bag_volume_m3"]], "no column is in the channel map"),
    ],
)
def test_bad_channels_raise_naming_the_column(
    tmp_path: Path, mutate: Callable[[pd.DataFrame], pd.DataFrame], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        write_isomme(tmp_path / "x", "T", mutate(_channels("sid2s")), "sid2s")
    assert not (tmp_path / "x").exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dummy_code": "hiii_10yo"}, "dummy_code"),
        ({"dummy_code": "y6"}, "dummy_code"),
        ({"test_name": "a/b"}, "test_name"),
        ({"test_name": "run.1"}, "test_name"),
        ({"metadata": {"Bad:key": "v"}}, "metadata key"),
        ({"metadata": {"Title": "two\nlines"}}, "line break"),
        ({"metadata": {"Title": "\u2192"}}, "latin-1"),
        ({"channel_map": {"head_ax_g": ChannelSpec("11HEAD0000??ACX", "g")}}, "16-character"),
        (
            {"channel_map": {"head_ax_g": ChannelSpec("11HEAD0000??ACX0", "g"),
                             "head_ay_g": ChannelSpec("11HEAD0000??ACX0", "g")}},
            "share code",
        ),
    ],
)
def test_bad_arguments_raise(tmp_path: Path, kwargs: dict[str, object], match: str) -> None:
    args = {"test_name": "T", "dummy_code": "sid2s", **kwargs}
    with pytest.raises(ValueError, match=match):
        write_isomme(tmp_path / "x", channels=_channels("sid2s"), **args)
    assert list(tmp_path.iterdir()) == []
