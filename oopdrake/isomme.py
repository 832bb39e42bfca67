"""ISO-MME (ISO/TS 13499) export of one run's dummy and airbag channels.

``write_isomme(out_dir, test_name, channels, dummy_code)`` writes one ISO-MME test folder::

    out_dir/
      <test_name>.mme            test-level metadata
      Channel/<test_name>.chn    channel list ("Name of channel 001 :<code> / <name>")
      Channel/<test_name>.001    channel header + one value per line, .002, ...

Every file is ``Name<padded to 28 columns>:value`` lines (CRLF line ends, latin-1), missing
values spelled ``NOVALUE``; a channel file's header is followed by its samples, one number per
line, with an implicit time axis (``Reference channel: implicit``, ``Time of first sample``,
``Sampling interval``, ``Number of samples``).  That is the layout pyisomme 1.1.0
(``pyisomme/isomme.py``, ``parsing.py``) reads back, and the layout of the ISO-MME files
published with it (``data/tests/ascii/``) and by NHTSA/BASt.

Channel codes (16 characters, ISO/TS 13499 RED B 1.6.2, as in pyisomme's
``channel_codes.xml``)::

    1 1 HEAD 00 00 Y6 AC X 0
    | | |    |  |  |  |  | +- filter class: 0 = unfiltered (the simulator applies no filter)
    | | |    |  |  |  |  +--- direction: X/Y/Z (SAE J211 axes), 0 = undefined
    | | |    |  |  |  +------ physical dimension: AC, FO, MO, DS, VE, PR
    | | |    |  |  +--------- fine location 3: the dummy type (Y6, Y7, S2, H3, ...)
    | | |    |  +------------ fine location 2: 01..04 = rib number
    | | |    +--------------- fine location 1: UP/LO (neck), LE/RI (struck-side ribs)
    | | +-------------------- main location: HEAD, NECK, TRRI, ABRI, CHST, AIRB
    | +---------------------- position: 1 = front left
    +------------------------ test object: 1 = vehicle 1

The dummy type is *fine location 3* (characters 11-12), not the last two characters.

Units and signs.  Head acceleration is written in g, neck forces in N and moments in Nm, as
logged (SAE J211 signs, unchanged).  Deflections are written in mm and their rates in m/s
as SAE J211 *displacements*: the simulator logs them positive in compression
(``oopdrake/sensors.py``), while ISO-MME ``DS`` channels carry the J211 sign of the rib or
sternum displacement: the sternum moves rearward (-X, so compression is negative, as
pyisomme's UN R137 chest-deflection limit of -42 mm expects); a left-side rib pushed in moves
to the right (+Y), a right-side rib to the left (-Y).  The default map's scale factors do
this (-1000, +1000, -1000 for sternum, left, right); a caller who wants the logged sign
passes its own ``channel_map``.  Bag pressure (absolute, as simulated) is written in kPa,
a decimal multiple of RED B's default pressure unit Pa.
"""

from __future__ import annotations

import re
import shutil
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from oopdrake.atomic import replace_folder
from oopdrake.occupant.dummies.tables import TABLES

__all__ = [
    "DEFAULT_CHANNEL_MAP",
    "DUMMY_CODES",
    "DUMMY_DESCRIPTIONS",
    "ChannelSpec",
    "default_channel_map",
    "write_isomme",
]

#: oopdrake dummy name -> ISO/TS 13499 dummy code (channel-code fine location 3), from each
#: dummy's table (``oopdrake.occupant.dummies.tables``, ``iso_code``).  Source: ISO/TS 13499
#: RED B 1.6.2 as shipped in pyisomme 1.1.0 ``channel_codes.xml``: Y6 = "Hybrid III 3 year old
#: Dummy (Part 572 P)", Y7 = "Hybrid III 6 year old Dummy (Part 572 N)" (not the other way
#: round; Y4/Y5 are the older Part 572 C/I children), S2 = "SID IIs Dummy", H3 = "Hybrid III
#: Mid-Sized Adult Male Dummy".  ``human_50m`` is a 50th-percentile male *human* model coded H3
#: (RED B also has VH = "50th Percentile Human Male", remark "Human Models": pass
#: ``dummy_code="VH"`` to use it).
DUMMY_CODES: dict[str, str] = {name: t.iso_code for name, t in TABLES.items()}

#: RED B 1.6.2 descriptions of the dummy codes used here (written to the .mme comments).
DUMMY_DESCRIPTIONS: dict[str, str] = {
    "Y6": "Hybrid III 3 year old Dummy (Part 572 P)",
    "Y7": "Hybrid III 6 year old Dummy (Part 572 N)",
    "S2": "SID IIs Dummy",
    "H3": "Hybrid III Mid-Sized Adult Male Dummy",
    "VH": "50th Percentile Human Male",
}

#: Placeholder for the dummy code in a ChannelSpec code (fine location 3, characters 11-12).
DUMMY_PLACEHOLDER = "??"
_DUMMY_SLICE = slice(10, 12)

_CODE_RE = re.compile(r"[A-Z0-9]{16}")
_DUMMY_CODE_RE = re.compile(r"[A-Z0-9]{2}")
_TEST_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
_NOVALUE = "NOVALUE"
_NEWLINE = "\r\n"
_ENCODING = "latin-1"
#: Samples and header numbers: 10 significant digits, E notation ("1.234567890E-03").
_NUMBER_FORMAT = ".9E"
#: Largest allowed deviation of a sample time from the uniform grid, relative to the interval.
TIME_GRID_RTOL = 1e-6
_DIRECTIONS = {"X": "X", "Y": "Y", "Z": "Z", "R": "R", "1": "1", "2": "2", "3": "3"}


@dataclass(frozen=True)
class ChannelSpec:
    """How one simulator column becomes one ISO-MME channel.

    ``code`` is the 16-character ISO channel code; ``"??"`` in fine location 3 (characters
    11-12) is replaced by the dummy code when writing (non-dummy channels, such as the
    airbag, carry their own fine location 3).  The written values are
    ``scale * column`` in ``unit`` (an ISO-MME unit string such as ``g``, ``N``, ``Nm``,
    ``mm``, ``m/s``, ``kPa``).
    """

    code: str
    unit: str
    scale: float = 1.0
    name: str = ""  #: "Name of the channel" (free text, latin-1, no line breaks)
    comment: str = ""  #: extra "Comments" line in the channel header (e.g. sign convention)

    def resolved_code(self, dummy_code: str) -> str:
        """The code with the dummy placeholder replaced by ``dummy_code``."""
        code = self.code
        if len(code) == 16 and code[_DUMMY_SLICE] == DUMMY_PLACEHOLDER:
            code = code[:10] + dummy_code + code[12:]
        return code


def default_channel_map(
    *, struck_side: str = "left", test_object: str = "1", position: str = "1"
) -> dict[str, ChannelSpec]:
    """The simulator column -> ISO channel map (see the module docstring for the conventions).

    ``struck_side`` ("left"/"right") picks the rib fine location 1 (``LE``/``RI``) and the sign
    of the lateral displacement; "front" (sternum dummies, as ``DummySpec.struck_side`` says)
    is accepted and leaves the lateral entries on the left.  ``test_object`` and ``position``
    are the first two code characters (default ``1``/``1``: vehicle 1, front left).
    """
    if struck_side not in ("left", "right", "front"):
        raise ValueError(f"struck_side = {struck_side!r} is not 'left', 'right' or 'front'")
    for label, value in (("test_object", test_object), ("position", position)):
        if not re.fullmatch(r"[A-Z0-9]", value):
            raise ValueError(f"{label} = {value!r} is not one character A-Z/0-9")
    p = test_object + position
    d = DUMMY_PLACEHOLDER
    out: dict[str, ChannelSpec] = {}
    for axis in "xyz":
        a = axis.upper()
        out[f"head_a{axis}_g"] = ChannelSpec(
            f"{p}HEAD0000{d}AC{a}0", "g", 1.0, f"Head CG acceleration {a}"
        )
    for level, fine in (("upper", "UP"), ("lower", "LO")):
        for quantity, dim, unit in (("f", "FO", "N"), ("m", "MO", "Nm")):
            for axis in "xyz":
                a = axis.upper()
                what = "force" if quantity == "f" else "moment"
                out[f"{level}_neck_{quantity}{axis}_{unit.lower()}"] = ChannelSpec(
                    f"{p}NECK{fine}00{d}{dim}{a}0", unit, 1.0,
                    f"{level.capitalize()} neck {what} {a}",
                )
    side = "RI" if struck_side == "right" else "LE"
    lateral_sign = -1.0 if struck_side == "right" else 1.0
    side_word = "right" if struck_side == "right" else "left"
    lateral_note = (
        f"SAE J211 Y displacement of the {side_word} (struck-side) rib: simulator deflection "
        f"(+ = compression) x {lateral_sign:+.0f}"
    )
    lateral = {
        "rib_upper": ("TRRI", "01", "Thorax rib upper"),
        "rib_middle": ("TRRI", "02", "Thorax rib middle"),
        "rib_lower": ("TRRI", "03", "Thorax rib lower"),
        "abdomen_upper": ("ABRI", "01", "Abdominal rib upper"),
        "abdomen_lower": ("ABRI", "02", "Abdominal rib lower"),
        **{f"rib{i}": ("TRRI", f"{i:02d}", f"Thorax rib {i}") for i in range(1, 5)},
    }
    for channel, (main, number, title) in lateral.items():
        stem = f"{p}{main}{side}{number}{d}"
        out[f"{channel}_deflection_m"] = ChannelSpec(
            f"{stem}DSY0", "mm", 1000.0 * lateral_sign, f"{title} {side_word} deflection Y",
            lateral_note,
        )
        out[f"{channel}_deflection_velocity_mps"] = ChannelSpec(
            f"{stem}VEY0", "m/s", lateral_sign, f"{title} {side_word} deflection rate Y",
            lateral_note,
        )
    sternum_note = (
        "SAE J211 X displacement of the sternum: simulator deflection x -1 (- = compression)"
    )
    out["sternum_deflection_m"] = ChannelSpec(
        f"{p}CHST0000{d}DSX0", "mm", -1000.0, "Chest (sternum) deflection X", sternum_note
    )
    out["sternum_deflection_velocity_mps"] = ChannelSpec(
        f"{p}CHST0000{d}VEX0", "m/s", -1.0, "Chest (sternum) deflection rate X", sternum_note
    )
    out["bag_pressure_pa"] = ChannelSpec(
        f"{p}AIRB0000ASPR00", "kPa", 1e-3, "Side airbag pressure (absolute)",
        "absolute gas pressure of the uniform-pressure bag model",
    )
    return out


#: ``default_channel_map()``: struck side left, vehicle 1, front left.
DEFAULT_CHANNEL_MAP: Mapping[str, ChannelSpec] = default_channel_map()


def _fmt(value: float) -> str:
    return format(float(value), _NUMBER_FORMAT)


def _check_text(what: str, text: str) -> str:
    """A header value or name: one latin-1 line."""
    if "\r" in text or "\n" in text:
        raise ValueError(f"{what}: {text!r} contains a line break")
    try:
        text.encode(_ENCODING)
    except UnicodeEncodeError as err:
        raise ValueError(f"{what}: {text!r} is not representable in latin-1") from err
    return text


def _header(items: list[tuple[str, str]]) -> str:
    return "".join(f"{name:<28}:{value}{_NEWLINE}" for name, value in items)


def _resolve_dummy_code(dummy_code: str) -> str:
    code = DUMMY_CODES.get(dummy_code, dummy_code)
    if not _DUMMY_CODE_RE.fullmatch(code):
        raise ValueError(
            f"dummy_code = {dummy_code!r} is neither one of {sorted(DUMMY_CODES)} nor a "
            "2-character ISO/TS 13499 dummy code (A-Z, 0-9)"
        )
    return code


def _time_grid(channels: pd.DataFrame) -> tuple[float, float, int]:
    """(time of first sample, sampling interval, number of samples) of a uniform ``time_s``."""
    if "time_s" not in channels.columns:
        raise ValueError("channels: column 'time_s' is missing")
    try:
        t = np.asarray(channels["time_s"], dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError("channels: column 'time_s' is not numeric") from err
    n = t.size
    if n < 2:
        raise ValueError(f"channels: column 'time_s' has {n} sample(s); at least 2 are needed")
    if not np.all(np.isfinite(t)):
        raise ValueError("channels: column 'time_s' contains NaN or infinite values")
    dt = (t[-1] - t[0]) / (n - 1)
    if not dt > 0:
        raise ValueError("channels: column 'time_s' is not increasing")
    deviation = np.max(np.abs(t - (t[0] + dt * np.arange(n))))
    if deviation > TIME_GRID_RTOL * dt:
        raise ValueError(
            f"channels: column 'time_s' is not uniformly sampled (a sample is {deviation:.3g} s "
            f"off the grid of interval {dt:.6g} s; ISO-MME channels need a constant interval)"
        )
    return float(t[0]), float(dt), n


def _column_values(channels: pd.DataFrame, column: str) -> np.ndarray:
    try:
        x = np.asarray(channels[column], dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"channels: column {column!r} is not numeric") from err
    bad = ~np.isfinite(x)
    if np.any(bad):
        raise ValueError(
            f"channels: column {column!r} has {int(bad.sum())} NaN/infinite value(s), first at "
            f"row {int(np.argmax(bad))}"
        )
    return x


def _channel_file(
    code: str, spec: ChannelSpec, column: str, values: np.ndarray, t0: float, dt: float
) -> str:
    n = values.size
    samples = [format(v, _NUMBER_FORMAT) for v in values.tolist()]
    written = np.array(samples, dtype=float)  # extremes of the file's values, not of the input
    i_max, i_min = int(np.argmax(written)), int(np.argmin(written))
    comments = [f"oopdrake column {column} x {spec.scale:.9g}, unfiltered simulation output"]
    if spec.comment:
        comments.append(_check_text(f"channel_map[{column!r}].comment", spec.comment))
    name = _check_text(f"channel_map[{column!r}].name", spec.name or column)
    items = [
        ("Channel code", code),
        ("Laboratory channel code", column),
        ("Customer channel code", _NOVALUE),
        ("Test object number", code[0]),
        ("Name of the channel", name),
        ("Location", code),
        ("Direction", _DIRECTIONS.get(code[14], _NOVALUE)),
        ("Dimension", code[12:14]),
        ("Unit", _check_text(f"channel_map[{column!r}].unit", spec.unit)),
        ("Reference system", "local"),
        ("Data source", "calculated"),
        ("Pre-filter type", _NOVALUE),
        ("Channel frequency class", _NOVALUE),
        ("Cut off frequency", _NOVALUE),
        ("Transducer type", _NOVALUE),
        ("Reference channel", "implicit"),
        ("Reference channel name", _NOVALUE),
        ("Time of first sample", _fmt(t0)),
        ("Sampling interval", _fmt(dt)),
        ("Number of samples", str(n)),
        ("First global maximum value", samples[i_max]),
        ("Time of maximum value", _fmt(t0 + i_max * dt)),
        ("First global minimum value", samples[i_min]),
        ("Time of minimum value", _fmt(t0 + i_min * dt)),
        ("Data status", "ok"),
        *(("Comments", c) for c in comments),
    ]
    return _header(items) + _NEWLINE.join(samples) + _NEWLINE


def _mme_file(test_name: str, dummy_code: str, metadata: Mapping[str, str] | None) -> str:
    description = DUMMY_DESCRIPTIONS.get(dummy_code, "see ISO/TS 13499 RED B")
    items: list[tuple[str, str]] = [
        ("Data format edition number", "1.6"),
        ("Laboratory name", _NOVALUE),
        ("Laboratory test ref. number", test_name),
        ("Customer name", _NOVALUE),
        ("Customer test ref. number", _NOVALUE),
        ("Title", "Out-of-position occupant, side airbag deployment (oopdrake simulation)"),
        ("Medium no./number of media", "1/1"),
        ("Timestamp", _NOVALUE),
        ("Type of the test", "Out-of-position side airbag deployment"),
        ("Subtype of the test", "Simulation"),
        ("Regulation", _NOVALUE),
        ("Date of the test", _NOVALUE),
        ("Number of test objects", "1"),
        ("Name of test object 1", "Seat-mounted side airbag fixture with occupant"),
        ("Comments", f"Occupant: dummy code {dummy_code} = {description} (ISO/TS 13499 RED B)"),
        ("Comments", "Simulated channels, unfiltered (filter class 0), SAE J211 sign convention"),
    ]
    for key, raw in (metadata or {}).items():
        key = _check_text("metadata key", str(key))
        if not key.strip() or ":" in key or key != key.strip():
            raise ValueError(f"metadata key {key!r}: must be non-empty, trimmed, without ':'")
        value = _check_text(f"metadata[{key!r}]", str(raw))
        names = [name for name, _ in items]
        if key != "Comments" and key in names:
            items[names.index(key)] = (key, value)
        else:
            items.append((key, value))
    return _header(items)


def _check_out_dir(out_dir: Path) -> None:
    if out_dir.exists():
        if not out_dir.is_dir():
            raise ValueError(f"{out_dir}: exists and is not a folder")
        entries = list(out_dir.iterdir())
        if entries and not any(p.suffix.lower() == ".mme" for p in entries):
            raise ValueError(
                f"{out_dir}: exists, is not empty and holds no .mme file; not replaced"
            )


def write_isomme(
    out_dir: Path,
    test_name: str,
    channels: pd.DataFrame,
    dummy_code: str,
    channel_map: Mapping[str, ChannelSpec] | None = None,
    metadata: Mapping[str, str] | None = None,
) -> Path:
    """Write ``channels`` as the ISO-MME test folder ``out_dir``; returns ``out_dir``.

    ``channels`` needs a uniformly sampled ``time_s`` column (seconds) and SI-unit columns
    named as the simulator logs them; every column in ``channel_map`` (default
    :data:`DEFAULT_CHANNEL_MAP`) becomes one channel, in map order; other columns are
    skipped.  ``dummy_code`` is an oopdrake dummy name (a :data:`DUMMY_CODES` key) or a
    2-character ISO dummy code; it fills the ``??`` of the map's codes.  ``metadata`` entries
    replace or extend the ``.mme`` descriptors (a ``Comments`` entry adds a comment).

    The folder is written beside ``out_dir`` and renamed into place (replacing a previous
    ISO-MME folder there); the output depends only on the arguments (no timestamps).

    Raises ``ValueError`` (naming the column or argument) for a missing, non-numeric or
    non-uniform ``time_s``, a NaN/infinite or non-numeric mapped column, an invalid code,
    unit, test name or dummy code, duplicate codes, or no mapped column at all.
    """
    out_dir = Path(out_dir)
    if not isinstance(test_name, str) or not _TEST_NAME_RE.fullmatch(test_name):
        raise ValueError(
            f"test_name = {test_name!r}: use letters, digits, '_' and '-' (it names the files)"
        )
    dummy = _resolve_dummy_code(dummy_code)
    spec_map = DEFAULT_CHANNEL_MAP if channel_map is None else channel_map
    t0, dt, n = _time_grid(channels)

    selected: list[tuple[str, str, ChannelSpec, np.ndarray]] = []
    seen: dict[str, str] = {}
    for column, spec in spec_map.items():
        if column == "time_s" or column not in channels.columns:
            continue
        code = spec.resolved_code(dummy)
        if not _CODE_RE.fullmatch(code):
            raise ValueError(
                f"channel_map[{column!r}].code = {spec.code!r} -> {code!r} is not a 16-character "
                "ISO channel code (A-Z, 0-9; '??' only as fine location 3)"
            )
        if code in seen:
            raise ValueError(
                f"channel_map: columns {seen[code]!r} and {column!r} share code {code}"
            )
        if not spec.unit.strip():
            raise ValueError(f"channel_map[{column!r}].unit is empty")
        if not np.isfinite(spec.scale) or spec.scale == 0:
            raise ValueError(
                f"channel_map[{column!r}].scale = {spec.scale!r} is not finite and nonzero"
            )
        seen[code] = column
        values = spec.scale * _column_values(channels, column) + 0.0  # + 0.0: no "-0.0"
        selected.append((column, code, spec, values))
    if not selected:
        raise ValueError("channels: no column is in the channel map; nothing to export")
    if len(selected) > 999:
        raise ValueError(f"{len(selected)} channels; ISO-MME numbers them .001 to .999")

    mme = _mme_file(test_name, dummy, metadata)
    chn_items = [("Instrumentation standard", _NOVALUE), ("Number of channels", str(len(selected)))]
    for i, (column, code, spec, _) in enumerate(selected, 1):
        chn_items.append((f"Name of channel {i:03d}", f"{code} / {spec.name or column}"))
    chn = _header(chn_items)

    _check_out_dir(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    tmp.chmod(0o755)
    try:
        channel_dir = tmp / "Channel"
        channel_dir.mkdir()
        for i, (column, code, spec, values) in enumerate(selected, 1):
            text = _channel_file(code, spec, column, values, t0, dt)
            (channel_dir / f"{test_name}.{i:03d}").write_bytes(text.encode(_ENCODING))
        (channel_dir / f"{test_name}.chn").write_bytes(chn.encode(_ENCODING))
        # the .mme last: its presence marks a complete folder
        (tmp / f"{test_name}.mme").write_bytes(mme.encode(_ENCODING))
        replace_folder(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir
