"""Local Sphinx extension: the theme's icons as inline SVG, without the Font Awesome kit.

pydata-sphinx-theme writes its icons as ``<i class="fa-solid fa-bars">`` (or ``<span>``) and
loads ``_static/scripts/fontawesome.js`` (1.45 MB, every icon of Font Awesome Free 6) to turn
them into ``<svg>`` in the browser. The site uses a dozen. ``templates/static/webpack-macros.html``
drops the kit from every page, and once the pages are written each such element is replaced by
the ``<svg>`` the kit would have made (``svg-inline--fa``, the same classes and attributes;
``book.css`` carries the kit's few sizing rules). The paths are read from the installed theme's
own ``fontawesome.js`` (its solid set, ``defineIcons("fas", ...)``), so they follow the theme;
an icon not in it stops the build.

The theme's stylesheet also draws a few icons itself, as characters of Font Awesome's solid
web font (admonition titles, download links, external links, breadcrumbs: ``--pst-icon-*``),
and that font is 156 KB. :func:`write_icon_font` subsets the theme's ``fa-solid-900.ttf`` to
the characters its stylesheets name outside the kit's own ``.fa-*`` classes (which the pages no
longer use) into ``_static/fonts/fa-solid-subset.woff``; ``book.css`` declares it under the
kit's family and weight after the theme does, so it is the face the browser loads. The kit's
``.fa-*`` rules themselves are dropped from the output's copy of the theme's stylesheet
(:func:`trim_theme_css`).

Font Awesome Free's icons are CC BY 4.0 and its font SIL OFL 1.1: each ``<svg>`` keeps the kit's
attribution comment, and the subset keeps the font's name table (copyright and licence).

Example
-------
>>> svg = inline_icons('<i class="fa-solid fa-bars"></i>', {"bars": (448, 512, "M0 96z")})
>>> svg.split(" d=")[0]  # doctest: +NORMALIZE_WHITESPACE
'<svg class="svg-inline--fa fa-solid fa-bars" aria-hidden="true" focusable="false"
  role="img" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 448 512"><!--! Font Awesome
  Free 6 by @fontawesome - https://fontawesome.com License -
  https://fontawesome.com/license/free --><path fill="currentColor"'
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pydata_sphinx_theme
from fontTools import subset
from sphinx.application import Sphinx
from sphinx.errors import ExtensionError

THEME_STATIC = (Path(pydata_sphinx_theme.__file__).parent / "theme" / "pydata_sphinx_theme"
                / "static")
KIT = THEME_STATIC / "scripts" / "fontawesome.js"
SOLID_FONT = THEME_STATIC / "vendor" / "fontawesome" / "webfonts" / "fa-solid-900.ttf"
ICON_FONT = Path("_static") / "fonts" / "fa-solid-subset.woff"  # in the output
# The kit's own icon classes, e.g. .fa-bell:before,.fa-bell-o:before{content:"\f0f3"}.
KIT_CLASS_RULE = re.compile(r'(?:\.fa-[\w-]+:{1,2}(?:before|after),?)+\{content:[^}]*\}')
PRIVATE_USE = re.compile(r'\\(f[0-9a-f]{3})|([\ue000-\uf8ff])')
# An icon element as the theme's templates write it: empty, with fa-solid among its classes.
ICON = re.compile(r'<(i|span) class="([^"]*\bfa-solid\b[^"]*)"([^>]*)>\s*</\1>')
# The solid set's definitions in the kit: name:[width,height,[aliases],"unicode","path"].
DEFINITION = re.compile(
    r'(?:"([a-z0-9-]+)"|(?<![\w"-])([a-z][a-z0-9]*)):\[(\d+),(\d+),\[[^\]]*\],"[0-9a-f]*","([^"]+)"\]'
)
ATTRIBUTION = ("<!--! Font Awesome Free 6 by @fontawesome - https://fontawesome.com License - "
               "https://fontawesome.com/license/free -->")


@functools.cache
def solid_icons(kit: Path = KIT) -> dict[str, tuple[int, int, str]]:
    """Every icon of the kit's solid set: name -> (width, height, SVG path)."""
    if not kit.is_file():
        raise ExtensionError(f"icons: the theme's Font Awesome kit {kit} is missing")
    js = kit.read_text(encoding="utf-8")
    end = js.find('d("fas",')
    start = js.rfind('d("far",', 0, end)  # the regular set is defined just before it
    if end < 0 or start < 0:
        raise ExtensionError(f"icons: {kit} has no solid set where expected (theme changed?)")
    return {(m.group(1) or m.group(2)): (int(m.group(3)), int(m.group(4)), m.group(5))
            for m in DEFINITION.finditer(js, start, end)}


def inline_icons(html: str, icons: dict[str, tuple[int, int, str]]) -> str:
    """Replace every Font Awesome icon element of ``html`` by its inline ``<svg>``."""
    def svg(m: re.Match) -> str:
        classes = m.group(2).split()
        names = [c[3:] for c in classes if c.startswith("fa-") and c[3:] in icons]
        if not names:
            raise ExtensionError(f"icons: no solid Font Awesome icon for class {m.group(2)!r}")
        width, height, path = icons[names[0]]
        attrs = m.group(3)
        extra = "" if "aria-hidden" in attrs else ' aria-hidden="true"'
        return (f'<svg class="svg-inline--fa {" ".join(classes)}"{attrs}{extra} focusable="false"'
                f' role="img" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width} {height}">'
                f'{ATTRIBUTION}<path fill="currentColor" d="{path}"></path></svg>')

    return ICON.sub(svg, html)


def css_icon_characters(css: str) -> set[int]:
    """The Font Awesome characters a stylesheet draws itself (outside the kit's classes).

    >>> sorted(map(hex, css_icon_characters(
    ...     '.fa-bell:before{content:"\\\\f0f3"} :root{--pst-icon-x:"\\uf019"}'
    ...     ' .toc:after{content:"\\\\f107"}')))
    ['0xf019', '0xf107']
    """
    rest = KIT_CLASS_RULE.sub("", css)
    return {int(m.group(1), 16) if m.group(1) else ord(m.group(2))
            for m in PRIVATE_USE.finditer(rest)}


def write_icon_font(outdir: Path) -> Path:
    """Subset the theme's solid Font Awesome font to what its stylesheets draw."""
    static = outdir / "_static"
    chars: set[int] = set()
    for css in sorted(static.rglob("*.css")):
        chars |= css_icon_characters(css.read_text(encoding="utf-8"))
    if not chars:
        raise ExtensionError("icons: no Font Awesome character in the theme's stylesheets")
    out = outdir / ICON_FONT
    out.parent.mkdir(parents=True, exist_ok=True)
    subset.main([str(SOLID_FONT), "--unicodes=" + ",".join(f"U+{c:04X}" for c in sorted(chars)),
                 "--flavor=woff", "--no-hinting", f"--output-file={out}"])
    return out


def trim_theme_css(outdir: Path) -> int:
    """Drop the kit's ``.fa-*:before{content:...}`` rules (86 KB of the theme's 397 KB
    stylesheet) from the output's copy: no page has an element drawn by them any more.
    Returns the bytes removed."""
    css = outdir / "_static" / "styles" / "pydata-sphinx-theme.css"
    if not css.is_file():
        return 0
    text = css.read_text(encoding="utf-8")
    trimmed = KIT_CLASS_RULE.sub("", text)
    css.write_text(trimmed, encoding="utf-8")
    return len(text.encode()) - len(trimmed.encode())


def _write_icons(app: Sphinx, exception: Exception | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    out = Path(app.outdir)
    for page in out.rglob("*.html"):
        if page.relative_to(out).parts[0] == "_static":
            continue  # the theme's template fragments, not pages
        html = page.read_text(encoding="utf-8")
        if "fa-solid" in html:
            page.write_text(inline_icons(html, solid_icons()), encoding="utf-8")
    write_icon_font(out)
    trim_theme_css(out)


def setup(app: Sphinx) -> dict:
    """Register the hook (Sphinx entry point)."""
    app.connect("build-finished", _write_icons)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
