"""Local Sphinx extension: the site's mathematics as MathML, written at build time (issue 20).

Every ``$...$``, ``$$...$$``, ``{math}`` block and notebook ``text/latex`` output (myst-nb
turns those into ``math_block`` nodes) is converted by the pure-Python ``latex2mathml``
(pinned in requirements.txt) into a ``<math>`` element, so no math engine loads in the page:
Chromium renders MathML Core natively since version 109, Firefox and Safari for longer, and
screen readers read it.

latex2mathml writes a few things MathML Core (what Chromium implements) does not have, and
lacks two TeX constructions the chapters use; :func:`tex_to_mathml` bridges both:

- ``\\begin{aligned}`` is converted as ``align*`` (the same right/left column pairs);
  a display whose top level holds ``\\\\`` is wrapped in ``split``, as Sphinx's MathJax
  renderer does (``sphinx/ext/mathjax.py``), since Core has no ``linebreak``;
- ``\\operatorname{atan2}`` becomes one upright ``<mi>atan2</mi>``, as ``\\sin`` becomes
  ``<mi>sin</mi>`` (latex2mathml leaves an empty ``<mo/>`` and italic letters);
- a table's ``columnalign``, ``columnspacing``, ``columnlines`` and ``rowlines`` (MathML 3
  attributes that Chromium ignores) become CSS on its cells: ``text-align``, ``padding``
  and the borders of ``\\hline`` and ``{c|cccc}``;
- named spaces (``negativethinmathspace`` for ``\\!``) become lengths or are dropped;
- TeX's spacing where Core's operator dictionary differs (compared with MathJax in screenshots
  of every chapter): a sign after an operator is unary, a full stop has no space, a function
  name is set off by thin spaces, operators in scripts have none, accents hug their letter,
  and ``\\left( x_i \\right)`` keeps the text's parentheses unless a fraction, table or root
  makes it taller (TeX's ``\\delimitershortfall``).

Each ``<math>`` carries its TeX as ``alttext`` (what a tool without MathML shows; never drawn),
and a displayed one is a tab stop, so that a keyboard can scroll it when it is wider than its
column. ``mathml_digest`` (this file and latex2mathml's version) is an html config value:
a change of the converter rewrites every page. An ``amsmath`` block (``nowrap``) is converted
like any other: latex2mathml reads its ``align`` and ``gather`` environments itself.

Anything still outside MathML Core, an unknown command (latex2mathml keeps ``\\foo`` as text),
a stray ``&`` or a line break is a build warning naming the page and line (the build runs with
``--warningiserror``): raw TeX never ships.

The maths are typeset in a subset of Latin Modern Math (``book/_static/fonts/robotics1-math.woff``,
made by ``book/_tools/math_font.py``; GUST font licence beside it), which has the OpenType MATH
table that Chromium needs to stretch brackets, roots and fraction bars. Once the pages are
written, :func:`write_site_font` cuts it down again to the characters the site's MathML holds
(with the italic letters Chromium draws a one-letter ``<mi>`` in, and, through the MATH table,
their larger sizes), half its size; a page without maths never requests it (a
``@font-face`` loads on first use).

Example
-------
>>> tex_to_mathml(r"\\operatorname{atan2}(y, x)", display=False)  # doctest: +ELLIPSIS
'<math display="inline" alttext="\\\\operatorname{atan2}(y, x)"><mrow><mi>atan2</mi>...'
"""

from __future__ import annotations

import hashlib
import re
import xml.etree.ElementTree as ET
from importlib.metadata import version
from pathlib import Path

from docutils import nodes
from fontTools import subset
from latex2mathml.converter import convert
from sphinx.application import Sphinx
from sphinx.config import Config
from sphinx.locale import _
from sphinx.util import logging
from sphinx.util.math import get_node_equation_number

logger = logging.getLogger(__name__)

RENDERER = "mathml"
#: The elements of MathML Core (https://w3c.github.io/mathml-core/, section 3): what Chromium
#: renders. Anything else (menclose, mfenced, ...) is shown as plain text or not at all.
CORE_ELEMENTS = frozenset(
    "math annotation annotation-xml maction merror mfrac mi mmultiscripts mn mo mover mpadded"
    " mphantom mprescripts mroot mrow ms mspace msqrt mstyle msub msubsup msup mtable mtd mtext"
    " mtr munder munderover none semantics".split()
)
#: MathML 3's named spaces (negative ones are dropped: Core's mspace has no negative width).
NAMED_SPACES = {
    "veryverythinmathspace": "0.0556em", "verythinmathspace": "0.1111em",
    "thinmathspace": "0.1667em", "mediummathspace": "0.2222em",
    "thickmathspace": "0.2778em", "verythickmathspace": "0.3333em",
    "veryverythickmathspace": "0.3889em",
}
#: Overscripts that are accents (\\dot, \\ddot, \\hat, \\bar, \\tilde, \\vec, ... as
#: latex2mathml writes them).
ACCENTS = frozenset("\u02d9\u00a8\u005e\u02c6\u00af\u203e\u007e\u02dc\u2192\u20d7"
                    "\u02c7\u02d8\u00b4\u0060")
SIGNS = frozenset("+\u2212-\u00b1\u2213")
OPENINGS = frozenset("([{|\u2016\u27e8\u230a\u2308")
CLOSINGS = frozenset(")]}|\u2016\u27e9\u230b\u2309")
#: What makes \\left...\\right fences stretch: content taller than a line of text.
TALL = frozenset({"mfrac", "mtable", "msqrt", "mroot", "munderover"})
OPERATORNAME = re.compile(r"\\operatorname\s*\{")
ENV = re.compile(r"\\(begin|end)\{([a-zA-Z*]+)\}")


class MathConversionError(ValueError):
    """A formula latex2mathml cannot turn into MathML Core; the message says why."""


def _top_level_newline(tex: str) -> bool:
    """Whether ``\\\\`` occurs in ``tex`` outside every ``\\begin``...``\\end`` environment.

    >>> _top_level_newline(r"a \\\\ b"), _top_level_newline(r"\\begin{matrix}a \\\\ b\\end{matrix}")
    (True, False)
    """
    depth = 0
    pos = 0
    for m in ENV.finditer(tex):
        if depth == 0 and "\\\\" in tex[pos:m.start()]:
            return True
        depth += 1 if m.group(1) == "begin" else -1
        pos = m.end()
    return depth == 0 and "\\\\" in tex[pos:]


def prepare_tex(tex: str, display: bool) -> str:
    """The TeX latex2mathml is given: ``aligned`` as ``align*``, a multi-line display in
    ``split``.

    >>> prepare_tex(r"\\begin{aligned}a &= b\\end{aligned}", True)
    '\\\\begin{align*}a &= b\\\\end{align*}'
    >>> prepare_tex("a &= b \\\\\\\\ c &= d", True)
    '\\\\begin{split}a &= b \\\\\\\\ c &= d\\\\end{split}'
    """
    tex = tex.strip().replace(r"\begin{aligned}", r"\begin{align*}")
    tex = tex.replace(r"\end{aligned}", r"\end{align*}")
    if display and _top_level_newline(tex):
        tex = rf"\begin{{split}}{tex}\end{{split}}"
    return tex


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _operatornames(tex: str) -> tuple[str, list[str]]:
    """Replace each ``\\operatorname{name}`` by ``\\sin`` (a function latex2mathml knows) and
    return the names in order, for :func:`_fix_tree` to put back.

    >>> _operatornames(r"\\operatorname{atan2}(y, x)")
    ('\\\\sin (y, x)', ['atan2'])
    """
    names: list[str] = []
    out = []
    pos = 0
    for m in OPERATORNAME.finditer(tex):
        end = tex.find("}", m.end())
        if end < 0:
            raise MathConversionError(r"an \operatorname{...} is not closed")
        names.append(re.sub(r"\\[,!;: ]|\s", "", tex[m.end():end]))
        out += [tex[pos:m.start()], r"\sin "]
        pos = end + 1
    out.append(tex[pos:])
    return "".join(out), names


def _cell_styles(table: ET.Element) -> None:
    """Carry a table's MathML 3 layout attributes to CSS on its cells (Core ignores them)."""
    spacing = table.attrib.pop("columnspacing", "").split()
    columnlines = table.attrib.pop("columnlines", "").split()
    rowlines = table.attrib.pop("rowlines", "").split()
    table.attrib.pop("rowspacing", None)
    rows = [r for r in table if _local(r.tag) == "mtr"]
    for i, row in enumerate(rows):
        cells = [c for c in row if _local(c.tag) == "mtd"]
        for j, cell in enumerate(cells):
            style = []
            align = cell.attrib.pop("columnalign", None)
            if align in ("left", "right"):
                style.append(f"text-align:{align}")
            if spacing:
                before = spacing[min(j - 1, len(spacing) - 1)] if j else "0em"
                after = spacing[min(j, len(spacing) - 1)] if j < len(cells) - 1 else "0em"
                style.append(f"padding-left:calc({before} / 2);padding-right:calc({after} / 2)")
            if columnlines and j < len(cells) - 1:
                if columnlines[min(j, len(columnlines) - 1)] == "solid":
                    style.append("border-right:1px solid")
            if rowlines and i < len(rows) - 1:
                if rowlines[min(i, len(rowlines) - 1)] == "solid":
                    style.append("border-bottom:1px solid")
            if style:
                cell.set("style", ";".join(style))


def _fix_tree(root: ET.Element) -> None:
    """Turn latex2mathml's output into MathML Core, in place (see the module docstring)."""
    for el in list(root.iter()):
        tag = _local(el.tag)
        if tag == "mtable":
            _cell_styles(el)
        elif tag == "mspace":
            width = el.get("width", "")
            if width.startswith("negative"):
                el.attrib.pop("width")
            elif width in NAMED_SPACES:
                el.set("width", NAMED_SPACES[width])
        elif tag == "mover" and len(el) == 2 and _is_mo(el[1], ACCENTS):
            el.set("accent", "true")  # a dot or hat hugs its letter, as in TeX
        elif tag == "mrow" and len(el) and el[0].get("fence") == "true":
            _size_fences(el)
    for parent in list(root.iter()):
        _tex_spacing(parent)
    _script_operators(root)


SCRIPTED = frozenset({"msub", "msup", "msubsup", "munder", "mover", "munderover"})


def _script_operators(root: ET.Element) -> None:
    """Operators inside a sub- or superscript get no space around them (``{}^{i-1}T_i``):
    TeX puts none around a binary operator or relation in script style, but Chromium
    keeps the dictionary's spaces, scaled down."""
    for el in root.iter():
        if _local(el.tag) in SCRIPTED and el.get("accent") != "true":
            for script in list(el)[1:]:
                for mo in script.iter():
                    if _is_mo(mo) and mo.get("lspace") is None:
                        mo.set("lspace", "0")
                        mo.set("rspace", "0")


def _is_mo(el: ET.Element, texts: frozenset[str] | None = None) -> bool:
    return _local(el.tag) == "mo" and (texts is None or (el.text or "") in texts)


def _size_fences(row: ET.Element) -> None:
    """``\\left( x \\right)`` around something of text height keeps the text's parentheses.

    Chromium stretches a fence to cover its content exactly, so a subscript alone picks a
    larger, wider variant; TeX (and MathJax) accept a delimiter slightly short of the content
    (``\\delimitershortfall``) and keep the normal one. Only content with a fraction, table or
    root makes the fences stretch.
    """
    tall = any(_local(d.tag) in TALL for d in row.iter() if d is not row)
    if not tall:
        for child in (row[0], row[-1]):
            if child.get("fence") == "true":
                child.set("stretchy", "false")


def _tex_spacing(parent: ET.Element) -> None:
    """TeX's spacing where MathML Core's operator dictionary differs from it.

    - a ``+``, ``-`` or ``\\pm`` first in its row or after another operator is unary (prefix
      form: no space), as TeX makes a binary after a relation or an opening;
    - a full stop is punctuation with no space around it (``<mo>.</mo>`` would get 0.28 em);
    - a function name (``\\sin``, ``\\operatorname{atan2}``: a multi-letter ``<mi>``) gets a thin
      space from the letter before it and the argument after it, unless that is an operator
      or its parenthesis.
    """
    children = list(parent)
    for i, child in enumerate(children):
        before = children[i - 1] if i else None
        after = children[i + 1] if i + 1 < len(children) else None
        if _is_mo(child, SIGNS) and (before is None or _is_mo(before) and
                                     (before.text or "") not in CLOSINGS):
            child.set("form", "prefix")
        elif _is_mo(child, frozenset({"."})):
            child.set("lspace", "0")
            child.set("rspace", "0")
        elif _local(child.tag) == "mi" and len(child.text or "") > 1 and child.text.isalnum():
            if before is not None and not _is_mo(before):
                parent.insert(list(parent).index(child), _thin_space())
            if after is not None and not _is_mo(after) and not _opens_with_fence(after):
                parent.insert(list(parent).index(child) + 1, _thin_space())


def _opens_with_fence(el: ET.Element) -> bool:
    while _local(el.tag) == "mrow" and len(el):
        el = el[0]
    return _is_mo(el) and (el.text or "") in OPENINGS


def _thin_space() -> ET.Element:
    return ET.Element("mspace", {"width": "0.1667em"})


def _put_back_names(root: ET.Element, tex: str, names: list[str]) -> None:
    """Give each ``\\operatorname`` placeholder its name.

    The formula's own ``\\sin`` and the placeholders come out as ``<mi>sin</mi>`` in the
    order they were written, so the TeX tells which is which.
    """
    order = [m.group(0) for m in re.finditer(r"\\operatorname\s*\{|\\sin(?![a-zA-Z])", tex)]
    sins = [el for el in root.iter() if _local(el.tag) == "mi" and el.text == "sin"]
    if len(sins) != len(order):
        raise MathConversionError(r"an \operatorname could not be placed in the MathML")
    placeholders = [el for el, what in zip(sins, order, strict=True) if what != r"\sin"]
    for el, name in zip(placeholders, names, strict=True):
        el.text = name


def _check(root: ET.Element) -> None:
    for el in root.iter():
        tag = _local(el.tag)
        if tag not in CORE_ELEMENTS:
            raise MathConversionError(f"<{tag}> is not MathML Core (Chromium does not draw it)")
        text = el.text or ""
        if "\\" in text:
            raise MathConversionError(f"the command {text.strip()} is unknown to latex2mathml")
        if tag == "mi" and "&" in text:
            raise MathConversionError("an '&' outside a table or aligned environment")
        if el.get("linebreak"):
            raise MathConversionError(r"a '\\' line break outside a table or aligned environment")
        variant = el.get("mathvariant")
        if variant not in (None, "normal"):
            raise MathConversionError(
                f"mathvariant={variant!r} (\\mathbf and the like) is not drawn by Chromium")


def tex_to_mathml(tex: str, display: bool) -> str:
    """One formula as a ``<math>`` element of MathML Core.

    Raises
    ------
    MathConversionError
        When latex2mathml fails on ``tex`` or leaves something Chromium would not draw.

    >>> tex_to_mathml(r"\\foo", display=True)
    Traceback (most recent call last):
    ...
    mathml.MathConversionError: the command \\foo is unknown to latex2mathml
    """
    prepared = prepare_tex(tex, display)
    source, names = _operatornames(prepared)
    try:
        xml = convert(source, display="block" if display else "inline")
    except Exception as exc:  # latex2mathml raises bare exceptions, often with no message
        detail = f": {exc}" if str(exc) else ""
        raise MathConversionError(
            f"latex2mathml cannot convert it ({type(exc).__name__}{detail})") from exc
    if "<mi>&</mi>" in xml:  # latex2mathml leaves a stray alignment mark unescaped
        raise MathConversionError("an '&' outside a table or aligned environment")
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise MathConversionError(f"latex2mathml wrote malformed MathML ({exc})") from exc
    _put_back_names(root, prepared, names)
    _fix_tree(root)
    _check(root)
    return _serialise(root, display, tex)


def _serialise(root: ET.Element, display: bool, tex: str) -> str:
    for el in root.iter():
        el.tag = _local(el.tag)
    root.attrib.pop("xmlns", None)
    root.set("display", "block" if display else "inline")
    # The TeX as the formula's text alternative, as Wikipedia's MathML carries it: what a
    # reader copies or a tool without MathML shows; never drawn.
    root.set("alttext", " ".join(tex.split()))
    if display:
        # A display wider than its column scrolls (book.css): as MathJax's containers were, it
        # is a tab stop, so a keyboard can scroll it (axe: scrollable-region-focusable).
        root.set("tabindex", "0")
    return ET.tostring(root, encoding="unicode", short_empty_elements=True)


def _convert(self, node: nodes.Element, tex: str, display: bool) -> str:
    try:
        return tex_to_mathml(tex, display)
    except MathConversionError as exc:
        logger.warning("cannot render %r as MathML: %s", tex.strip()[:80], exc, location=node)
        return '<span class="math-error">[formula not rendered]</span>'


def visit_math(self, node: nodes.math) -> None:
    """Inline maths: ``<span class="math"><math display="inline">...</math></span>``."""
    self.body.append(self.starttag(node, "span", "", CLASS="math notranslate nohighlight"))
    self.body.append(_convert(self, node, node.astext(), display=False) + "</span>")
    raise nodes.SkipNode


def visit_displaymath(self, node: nodes.math_block) -> None:
    """Display maths; several equations (parts separated by a blank line) are stacked, each
    its own ``<math display="block">``, and a numbered one keeps Sphinx's ``eqno`` link."""
    self.body.append(self.starttag(node, "div", CLASS="math notranslate nohighlight"))
    if node.get("number"):
        number = get_node_equation_number(self, node)
        self.body.append(f'<span class="eqno">({number})')
        self.add_permalink_ref(node, _("Link to this equation"))
        self.body.append("</span>")
    parts = [p for p in node.astext().split("\n\n") if p.strip()]
    maths = "".join(_convert(self, node, part, display=True) for part in parts)
    # The theme lays div.math out as a reversed flex row: stack several equations in one item.
    if len(parts) > 1:
        maths = f'<span class="math-stack">{maths}</span>'
    self.body.append(maths + "</div>\n")
    raise nodes.SkipNode


FONT = Path("_static") / "fonts" / "robotics1-math.woff"  # in the sources and the output
MATH_ELEMENT = re.compile(r"<math\b.*?</math>", re.DOTALL)
# Always kept: printable ASCII and Latin-1 (for \text), and the radical sign, which <msqrt>
# and <mroot> draw without holding it as text.
ALWAYS = "U+0020-007E,U+00A0-00FF,U+221A"
# The layout features the maths need (as book/_tools/math_font.py keeps).
FEATURES = "ssty,flac,dtls,ccmp,kern"
# Unicode's mathematical italic for the letters Chromium draws a one-letter <mi> in (MathML
# Core's "italic" text transform): the Latin and Greek letters and a few symbols.
ITALIC_SPECIAL = {"h": 0x210E, "ı": 0x1D6A4, "ȷ": 0x1D6A5, "∇": 0x1D6FB, "∂": 0x1D715,
                  "ϵ": 0x1D716, "ϑ": 0x1D717, "ϰ": 0x1D718, "ϕ": 0x1D719, "ϱ": 0x1D71A,
                  "ϖ": 0x1D71B}


def italic(c: str) -> int | None:
    """The mathematical italic code point of a letter, or None.

    >>> [hex(italic(c)) for c in "ahAθ"], italic("1")
    (['0x1d44e', '0x210e', '0x1d434', '0x1d703'], None)
    """
    o = ord(c)
    if c in ITALIC_SPECIAL:
        return ITALIC_SPECIAL[c]
    for first, last, base in ((0x61, 0x7A, 0x1D44E), (0x41, 0x5A, 0x1D434),
                              (0x3B1, 0x3C9, 0x1D6FC), (0x391, 0x3A9, 0x1D6E2)):
        if first <= o <= last:
            return base + o - first
    return None


def math_characters(html: str) -> set[str]:
    """The characters inside the ``<math>`` elements of a page.

    >>> sorted(math_characters('<p>x</p><math display="inline"><mi>θ</mi><mo>≤</mo></math>'))
    ['θ', '≤']
    """
    chars: set[str] = set()
    for m in MATH_ELEMENT.finditer(html):
        text = re.sub(r"<[^>]+>", "", m.group(0))
        chars |= set(text.replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"))
    return chars


def write_site_font(srcdir: Path, outdir: Path) -> Path:
    """Write the output's maths font: the sources' subset cut to what the pages use."""
    chars: set[str] = set()
    for page in outdir.rglob("*.html"):
        chars |= math_characters(page.read_text(encoding="utf-8"))
    points = {ord(c) for c in chars} | {i for i in map(italic, chars) if i is not None}
    unicodes = ",".join([ALWAYS, *(f"U+{p:04X}" for p in sorted(points))])
    out = outdir / FONT
    out.parent.mkdir(parents=True, exist_ok=True)
    subset.main([str(srcdir / "book" / FONT), f"--unicodes={unicodes}",
                 f"--layout-features={FEATURES}", "--no-hinting",
                 "--flavor=woff", f"--output-file={out}"])
    return out


def _write_font(app: Sphinx, exception: Exception | None) -> None:
    if exception is None and app.builder.format == "html":
        write_site_font(Path(app.srcdir), Path(app.outdir))


def renderer_digest() -> str:
    """What the pages' MathML depends on besides their TeX: this file and latex2mathml."""
    h = hashlib.sha256(Path(__file__).read_bytes())
    h.update(version("latex2mathml").encode())
    return h.hexdigest()[:16]


def _configure(app: Sphinx, config: Config) -> None:
    # An html-rebuild config value: when the converter changes, Sphinx rewrites every page
    # (it would otherwise keep the MathML of the previous converter until a page's source
    # changes).
    config.mathml_digest = renderer_digest()


def setup(app: Sphinx) -> dict:
    """Register the renderer (Sphinx entry point); ``html_math_renderer = "mathml"`` picks it."""
    app.add_html_math_renderer(RENDERER, (visit_math, None), (visit_displaymath, None))
    app.add_config_value("mathml_digest", "", "html")
    app.connect("config-inited", _configure)
    app.connect("build-finished", _write_font)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
