"""Make the site's maths font: a subset of Latin Modern Math as WOFF (issue 20).

Chromium draws MathML with the OpenType MATH table of the font it is given (stretchy brackets,
radicals, fraction rules, script sizes); no common system font has one. The subset keeps the
characters the site's MathML uses (Latin, Greek, the mathematical italic letters Chromium maps
single-letter ``<mi>`` to, operators, arrows, delimiters) and, through the MATH table, their
larger sizes and stretch pieces. The result is committed as
``book/_static/fonts/robotics1-math.woff`` (family "Robotics1 Math": the GUST Font License
asks a derived font to be renamed); run this only to remake it::

    apt-get download fonts-lmodern && dpkg-deb -x fonts-lmodern_*.deb /tmp/lm
    .venv/bin/python book/_tools/math_font.py \
        /tmp/lm/usr/share/texmf/fonts/opentype/public/lm-math/latinmodern-math.otf

WOFF (zlib) rather than WOFF2 needs no Brotli module; fontTools is already pinned.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fontTools import subset
from fontTools.ttLib import TTFont

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "book" / "_static" / "fonts" / "robotics1-math.woff"
# The GUST Font License asks that a derived font be renamed, file and family alike.
FAMILY = "Robotics1 Math"
UNICODES = (
    "U+0020-007E,U+00A0-00FF,U+0131,U+0237,U+02C6-02DC,U+0300-036F,U+0391-03A9,U+03B1-03C9,"
    "U+03D1,U+03D5,U+03F5,U+2016,U+2025-2026,U+2032-2034,U+2061-2064,U+2190-21FF,U+2200-22FF,U+2308-230B,"
    "U+27E8-27E9,U+27F5-27FA,U+1D434-1D467,U+1D6A4-1D6A5,U+1D6E2-1D71B"
)
# ssty: the script-size glyphs; flac: flattened accents; dtls: dotless i/j under accents.
FEATURES = "ssty,flac,dtls,ccmp,kern"
# Subscript placement as TeX (and MathJax, which the site used before) sets it: Latin Modern
# Math gives TeX's sub2 (0.247 em, meant for a subscript under a superscript) for every
# subscript and drops it 0.2 em below a base's descender, so q_1 sat a full descender lower
# than MathJax put it. TeX's sub1 and sub_drop of cmsy10, in font units (1000 per em).
MATH_CONSTANTS = {"SubscriptShiftDown": 150, "SubscriptBaselineDropMin": 50}


def make(source: Path, out: Path = OUT) -> int:
    """Write the subset of ``source`` to ``out``; returns its size in bytes."""
    if not source.is_file():
        raise SystemExit(f"math_font: {source} is not a file")
    out.parent.mkdir(parents=True, exist_ok=True)
    subset.main([str(source), f"--unicodes={UNICODES}", f"--layout-features={FEATURES}",
                 "--no-hinting", "--flavor=woff", f"--output-file={out}"])
    rename(out)
    return out.stat().st_size


def rename(font_file: Path) -> None:
    """Give the subset its own family and full names (name IDs 1, 3, 4, 6, 16) and TeX's
    subscript placement (:data:`MATH_CONSTANTS`)."""
    font = TTFont(font_file)
    constants = font["MATH"].table.MathConstants
    for name, value in MATH_CONSTANTS.items():
        getattr(constants, name).Value = value
    names = font["name"]
    for record in list(names.names):
        if record.nameID in (1, 3, 4, 6, 16):
            value = FAMILY.replace(" ", "") if record.nameID == 6 else FAMILY
            names.setName(value, record.nameID, record.platformID, record.platEncID,
                          record.langID)
    names.setName("Subset of Latin Modern Math (GUST) made by book/_tools/math_font.py", 5,
                  3, 1, 0x409)
    font.save(font_file)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="latinmodern-math.otf (Debian fonts-lmodern)")
    args = parser.parse_args()
    print(f"{OUT.relative_to(ROOT)}: {make(args.source)} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
