"""The site's build-time extensions as pure functions (issue 20): TeX to MathML Core, the icons,
the figures. No build, no browser: these run in the fast tier.
"""

from __future__ import annotations

import doctest
import re

import numpy as np
import pytest
from PIL import Image

from book._ext import book_assets, icons, images, mathml
from book._ext.mathml import MathConversionError, tex_to_mathml


@pytest.mark.parametrize("module", [mathml, icons, images, book_assets])
def test_the_extensions_examples(module):
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE | doctest.IGNORE_EXCEPTION_DETAIL
    failed, tried = doctest.testmod(module, optionflags=flags)
    assert tried > 0 and failed == 0


def tags(xml: str) -> list[str]:
    return re.findall(r"<([a-z]+)", xml)


def test_aligned_becomes_a_table_aligned_right_then_left():
    xml = tex_to_mathml(r"\begin{aligned} q_5 &= a, \\ q_4 &= b \end{aligned}", display=True)
    assert tags(xml).count("mtr") == 2 and "&" not in xml.replace("&amp;", "")
    assert xml.count("text-align:right") == 2 and xml.count("text-align:left") == 2
    assert "columnalign" not in xml and "columnspacing" not in xml  # not MathML Core


def test_a_display_with_line_breaks_is_split_into_rows():
    assert tags(tex_to_mathml(r"a &= b \\ c &= d", display=True)).count("mtr") == 2
    with pytest.raises(MathConversionError, match="line break"):
        tex_to_mathml(r"a \\ b", display=False)  # inline: no table to put the rows in


def test_operatorname_is_one_upright_name_and_a_real_sin_stays_sin():
    xml = tex_to_mathml(r"\sin x + \operatorname{atan2}(y, x) - \sin z", display=False)
    assert re.findall(r"<mi>([a-z0-9]{2,})</mi>", xml) == ["sin", "atan2", "sin"]
    assert "<mo />" not in xml


def test_array_rules_become_cell_borders():
    xml = tex_to_mathml(r"\begin{array}{c|cc} i & a & b \\ \hline 1 & 2 & 3 \\ 4 & 5 & 6"
                        r"\end{array}", display=True)
    rows = re.findall(r"<mtr>(.*?)</mtr>", xml)
    cells = [re.findall(r"<mtd([^>]*)>", r) for r in rows]
    # The vertical rule after the first column, on every row; the \hline under the first row.
    assert all("border-right" in row[0] and "border-right" not in row[1] for row in cells)
    assert all("border-bottom" in c for c in cells[0])
    assert not any("border-bottom" in c for row in cells[1:] for c in row)
    assert "columnlines" not in xml and "rowlines" not in xml


def test_fences_stretch_only_around_tall_content():
    # Each side of the edge: a subscript keeps the text's parentheses, a fraction stretches them.
    short = tex_to_mathml(r"\cos{\left(\theta_{i} \right)}", display=True)
    tall = tex_to_mathml(r"\left(\frac{a}{b}\right)", display=True)
    assert short.count('stretchy="false"') == 2 and 'stretchy="true"' not in short
    assert tall.count('stretchy="true"') == 2


def test_tex_spacing():
    unary = tex_to_mathml(r"x = - \frac{a}{b}", display=True)
    binary = tex_to_mathml(r"x - y", display=True)
    assert '<mo form="prefix">−</mo>' in unary and "form" not in binary
    assert '<mover accent="true">' in tex_to_mathml(r"\ddot\theta", display=False)
    assert '<mo lspace="0" rspace="0">−</mo>' in tex_to_mathml(r"{}^{i-1}T_i", display=True)
    assert '<mo lspace="0" rspace="0">.</mo>' in tex_to_mathml(r"r_{in} .", display=True)
    # A thin space between a letter and a function name, none before its parenthesis.
    assert re.search(r"</msub><mspace width=\"0.1667em\" /><mi>cos</mi><mrow>",
                     tex_to_mathml(r"a_i \cos{\left(x\right)}", display=True))


@pytest.mark.parametrize(("tex", "why"), [
    (r"\foo x", r"the command \\foo is unknown"),
    (r"\boxed{x}", "menclose"),
    (r"\boldsymbol{x}", "mathvariant"),
    (r"\begin{bmatrix} [a]_b & c \end{bmatrix}", "cannot convert"),
    (r"a & b", "'&'"),
])
def test_what_chromium_would_not_draw_is_an_error_saying_why(tex, why):
    with pytest.raises(MathConversionError, match=why):
        tex_to_mathml(tex, display=True)


class _Translator:
    """The few members of Sphinx's HTML translator the math visitors use."""

    def __init__(self):
        self.body: list[str] = []

    def starttag(self, node, tag, suffix="", **attrs):
        return f'<{tag} class="{attrs.get("CLASS", "")}">'


def test_a_formula_that_cannot_convert_is_a_build_warning_and_no_raw_tex(monkeypatch):
    from docutils import nodes

    warned = []
    monkeypatch.setattr(mathml.logger, "warning", lambda *a, **k: warned.append((a, k)))
    t = _Translator()
    node = nodes.math(text=r"\foo{x}")
    with pytest.raises(nodes.SkipNode):
        mathml.visit_math(t, node)
    assert len(warned) == 1 and warned[0][1]["location"] is node
    assert "\\foo" not in "".join(t.body) and "math-error" in "".join(t.body)


def test_equations_of_one_block_are_stacked():
    from docutils import nodes

    t = _Translator()
    block = nodes.math_block(text="a = b\n\nc = d", nowrap=False, number=None)
    with pytest.raises(nodes.SkipNode):
        mathml.visit_displaymath(t, block)
    html = "".join(t.body)
    assert html.count('<math display="block"') == 2 and 'class="math-stack"' in html
    one = _Translator()
    with pytest.raises(nodes.SkipNode):
        mathml.visit_displaymath(one, nodes.math_block(text="a = b", nowrap=False, number=None))
    assert "math-stack" not in "".join(one.body)


def test_an_icon_the_kit_does_not_have_stops_the_build():
    from sphinx.errors import ExtensionError

    with pytest.raises(ExtensionError, match="fa-nothing"):
        icons.inline_icons('<i class="fa-solid fa-nothing"></i>', {"bars": (1, 1, "M0z")})


def test_the_theme_kit_has_every_icon_the_templates_use():
    kit = icons.solid_icons()
    assert {"bars", "list", "outdent", "arrow-up", "angle-left", "angle-right",
            "magnifying-glass", "sun", "moon", "circle-half-stroke"} <= set(kit)


@pytest.mark.parametrize(("quality", "kept"), [(images.MIN_PSNR, True),
                                               (images.MIN_PSNR - 0.01, False)])
def test_a_figure_is_requantised_only_at_or_above_the_quality_edge(quality, kept, tmp_path,
                                                                   monkeypatch):
    colours = np.array([[255, 255, 255, 255], [31, 119, 180, 255], [255, 127, 14, 255]])
    pixels = colours[np.random.default_rng(0).integers(0, 3, (64, 64))].astype(np.uint8)
    figure = tmp_path / "f.png"
    Image.fromarray(pixels, "RGBA").save(figure)
    before = figure.read_bytes()
    monkeypatch.setattr(images, "psnr", lambda a, b: quality)
    assert images.requantise(figure) is kept
    assert (figure.read_bytes() != before) is kept
    assert (Image.open(figure).mode == "P") is kept
