"""Local Sphinx extension: the theme's icons as inline SVG, without the Font Awesome kit.

pydata-sphinx-theme writes its icons as ``<i class="fa-solid fa-bars">`` (or ``<span>``) and
loads ``_static/scripts/fontawesome.js`` (1.45 MB, every icon of Font Awesome Free 6) to turn
them into ``<svg>`` in the browser. The site uses a dozen. ``templates/static/webpack-macros.html``
drops the kit from every page, and once the pages are written each such element is replaced by
the ``<svg>`` the kit would have made (``svg-inline--fa``, the same classes and attributes;
``book.css`` carries the kit's few sizing rules). The paths are read from the installed theme's
own ``fontawesome.js`` (its solid set, ``defineIcons("fas", ...)``), so they follow the theme;
an icon not in it stops the build.

Font Awesome Free's icons are CC BY 4.0: each ``<svg>`` keeps the kit's attribution comment.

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
from sphinx.application import Sphinx
from sphinx.errors import ExtensionError

KIT = (Path(pydata_sphinx_theme.__file__).parent / "theme" / "pydata_sphinx_theme" / "static"
       / "scripts" / "fontawesome.js")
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


def setup(app: Sphinx) -> dict:
    """Register the hook (Sphinx entry point)."""
    app.connect("build-finished", _write_icons)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
