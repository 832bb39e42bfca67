"""Per-dummy constants used by the injury criteria, all in one place.

Keys are the dummy registry names.  Sources:

* VC scale factor and deformation constant: docs/study.md §8 (same values in pyisomme 1.1.0
  ``calculate/vc.py``: H3 1.3/0.229 m, S2 1.0/0.138 m, 3-/6-year-old 1.3/0.122 m, 1.3/0.143 m).
* Nij intercepts of the children and SID-IIs: docs/study.md §6 (the TWG 2003 out-of-position
  values; the SID-IIs ones equal FMVSS 208's Hybrid III 5th-female out-of-position intercepts,
  also in pyisomme ``calculate/neck_nij.py``, dummy "HF", ``oop=True``: 3880/3880 N, 155/61 N·m).
* Nij intercepts of the 50th male: FMVSS 208 S6.6 (49 CFR 571.208), in-position Hybrid III
  50th male: Fzc 6806 N tension, 6160 N compression, Myc 310 N·m flexion, 135 N·m extension
  (pyisomme ``neck_nij.py``, dummy "H3", ``oop=False``, has the same numbers).
* Occipital-condyle offset D in MOCy = My − D·Fx: 0.01778 m for the Hybrid III 50th male and
  5th female (FMVSS 208 S6.6; pyisomme ``calculate/neck_moc.py``: H3 and HF 0.01778 m).  The
  Hybrid III 3- and 6-year-old values are **[reading]**: 0.01778 m is assumed (docs/study.md §8 says
  to check the child values in FMVSS 208; no source for a different child value could be read
  here) — verify against the dummy's upper-neck load-cell drawing before publishing Nij.
  SID-IIs uses the Hybrid III 5th-female head/neck load cell value, also **[reading]**.

``human_50m`` is the 50th-percentile (human model) occupant of the Heidelberg validation case;
its constants are those of the Hybrid III 50th male.
"""

from __future__ import annotations

from dataclasses import dataclass

from oopdrake.injury._validate import known_name

#: Standard gravity (m/s²), for converting acceleration to g.
STANDARD_GRAVITY_MPS2 = 9.80665

#: Hybrid III upper-neck load cell to occipital condyle distance (m), FMVSS 208 S6.6.
HIII_CONDYLE_OFFSET_M = 0.01778


@dataclass(frozen=True)
class DummyConstants:
    """Constants of one dummy: VC scaling, Nij intercepts (positive magnitudes), condyle offset.

    Units: ``deformation_constant_m`` and ``condyle_offset_m`` in m, ``fzc_*`` in N, ``myc_*``
    in N·m; ``vc_scale_factor`` is dimensionless.
    """

    vc_scale_factor: float
    deformation_constant_m: float
    fzc_tension_n: float
    fzc_compression_n: float
    myc_flexion_nm: float
    myc_extension_nm: float
    condyle_offset_m: float


DUMMY_CONSTANTS: dict[str, DummyConstants] = {
    "hiii_3yo": DummyConstants(
        vc_scale_factor=1.3,
        deformation_constant_m=0.122,
        fzc_tension_n=2120.0,
        fzc_compression_n=2120.0,
        myc_flexion_nm=68.0,
        myc_extension_nm=27.0,
        condyle_offset_m=HIII_CONDYLE_OFFSET_M,  # [reading], see module docstring
    ),
    "hiii_6yo": DummyConstants(
        vc_scale_factor=1.3,
        deformation_constant_m=0.143,
        fzc_tension_n=2800.0,
        fzc_compression_n=2800.0,
        myc_flexion_nm=93.0,
        myc_extension_nm=37.0,
        condyle_offset_m=HIII_CONDYLE_OFFSET_M,  # [reading], see module docstring
    ),
    "sid2s": DummyConstants(
        vc_scale_factor=1.0,
        deformation_constant_m=0.138,
        fzc_tension_n=3880.0,
        fzc_compression_n=3880.0,
        myc_flexion_nm=155.0,
        myc_extension_nm=61.0,
        condyle_offset_m=HIII_CONDYLE_OFFSET_M,  # HIII 5th-female value, [reading]
    ),
    "human_50m": DummyConstants(
        vc_scale_factor=1.3,
        deformation_constant_m=0.229,
        fzc_tension_n=6806.0,
        fzc_compression_n=6160.0,
        myc_flexion_nm=310.0,
        myc_extension_nm=135.0,
        condyle_offset_m=HIII_CONDYLE_OFFSET_M,
    ),
}

#: The dummy registry names known to the injury package.
DUMMY_NAMES: tuple[str, ...] = tuple(DUMMY_CONSTANTS)


def dummy_constants(dummy: str) -> DummyConstants:
    """Constants of ``dummy``; ValueError listing the known names if it is unknown."""
    known_name("dummy", dummy, DUMMY_NAMES)
    return DUMMY_CONSTANTS[dummy]
