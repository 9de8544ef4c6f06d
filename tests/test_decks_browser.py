"""Every chapter deck of both editions on a 1280x720 projector, opened from disk with no network, walked slide by slide.

For every slide and sub-slide of every deck (tests/deck_walk.js measures them in the page): the slide fits the
deck's design height without scrolling and the screen's width; each flipbook shows its picture and its slider
on screen together; no text is smaller than 14 px on screen (a formula counts at its own size: MathJax's sub-
and superscripts are smaller by design); rendered math shows no literal backslash (``\\texttt{GL\\_LINEAR}``);
numbers in tables and printed text tables do not wrap; the notes that S shows from disk leave the slide's left
edge on screen; and index.html counts every slide reveal counts, vertical ones included.

The decks are those of ``make slides`` in build/slides/ and build/slides/fr/ when they are newer than the notebooks and the code that
makes them; otherwise this builds them there first (several minutes: it runs every notebook). GLFX_DECKS=<folder>
walks decks built elsewhere (for instance from another commit, to see what this test finds there).
Debian's /usr/bin/chromium through Playwright (GLFX_CHROMIUM to point elsewhere); never ``playwright install``.
"""
import io
import os
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import slides  # noqa: E402

pytestmark = pytest.mark.browser

SCREEN = {"width": 1280, "height": 720}
MIN_TEXT_PX = 14
CHROMIUM = os.environ.get("GLFX_CHROMIUM", "/usr/bin/chromium")
WALK = (Path(__file__).with_name("deck_walk.js")).read_text(encoding="utf-8")
# what a deck is made from: a deck older than any of these is stale
SOURCES = [ROOT / "tools" / "slides.py", ROOT / "lib" / "glfx" / "flipbook.py",
           *sorted((ROOT / "tools" / "templates").rglob("*")),
           *sorted((ROOT / "lib" / "glfx" / "locale").rglob("*.mo"))]      # the words a French deck prints


def _fresh(out: Path, notebooks) -> bool:
    if not (out / "index.html").is_file():
        return False
    newest_code = max(p.stat().st_mtime for p in SOURCES if p.is_file())
    for nb in notebooks:
        deck = out / f"{nb.stem}.html"
        if not deck.is_file() or deck.stat().st_mtime < max(newest_code, nb.stat().st_mtime):
            return False
    return True


@pytest.fixture(scope="module")
def deck_dir():
    if os.environ.get("GLFX_DECKS"):
        out = Path(os.environ["GLFX_DECKS"])
        assert (out / "index.html").is_file(), f"GLFX_DECKS={out} holds no index.html (build it with make slides)"
        return out
    out = ROOT / "build" / "slides"
    # both editions, as make slides builds them: the French decks in build/slides/fr/ (French prose is longer,
    # so it must fit the projector too)
    for source, target in ((ROOT / "notebooks" / "fr", out / "fr"), (ROOT / "notebooks", out)):
        notebooks = slides.find_notebooks([str(source)])
        if not _fresh(target, notebooks):
            slides.build(notebooks, target, stream=io.StringIO())
    return out


@pytest.fixture(scope="module")
def walked(deck_dir):
    """{deck name: the walk's result}, every deck opened from file:// with every http(s) request refused."""
    from playwright.sync_api import sync_playwright

    if not os.path.exists(CHROMIUM):
        pytest.fail(f"{CHROMIUM} is missing: apt-get install chromium (or set GLFX_CHROMIUM); "
                    "never `playwright install`")
    decks = [p for d in (deck_dir, deck_dir / "fr") for p in sorted(d.glob("*.html")) if p.name != "index.html"]
    assert decks, f"no decks in {deck_dir}"
    remote = []
    results = {}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                     args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"])
        try:
            page = browser.new_page(viewport=SCREEN)
            page.route(re.compile(r"^(https?|wss?):"), lambda route: (remote.append(route.request.url), route.abort()))
            for deck in decks:
                page.goto(deck.as_uri())
                page.wait_for_function("document.body.getAttribute('data-glfx-reveal') === 'ready' && "
                                       "document.body.hasAttribute('data-glfx-mathjax')", timeout=90_000)
                name = deck.stem if deck.parent == deck_dir else f"{deck.parent.name}/{deck.stem}"
                results[name] = page.evaluate(WALK)
                results[name]["errors"] = page.evaluate(
                    "[document.body.getAttribute('data-glfx-errors'), document.body.getAttribute('data-glfx-mathjax-errors')]")
        finally:
            browser.close()
    assert not remote, f"decks asked the network for {remote[:5]}"
    return results


def _where(deck, s):
    return f"{deck} slide {s['h'] + 1}.{s['v'] + 1} (cell {s['cell']})"


def _slides(walked):
    return [(deck, s) for deck, res in walked.items() for s in res["slides"]]


def test_every_slide_fits_the_design_height(walked):
    tall = [f"{_where(d, s)}: {max(s['height'], s['content'])} px of {s['design']}"
            + (" (scrolls)" if s["scrolls"] else "")
            for d, s in _slides(walked) if s["scrolls"] or max(s["height"], s["content"]) > s["design"] + 1]
    total = len(_slides(walked))
    assert not tall, f"{len(tall)} of {total} slides do not fit their design height:\n" + "\n".join(tall)


def test_every_slide_fits_the_screen_width(walked):
    wide = [f"{_where(d, s)}: {', '.join(s['wide'])}" for d, s in _slides(walked) if s["wide"]]
    assert not wide, f"{len(wide)} slides reach past the screen's edges:\n" + "\n".join(wide)


def test_the_deck_is_designed_for_the_screen(walked):
    """1280x720 shows the slides at (nearly) their design size, so px on the slide are px on the projector."""
    for deck, res in walked.items():
        assert res["design"] == [SCREEN["width"], SCREEN["height"]], f"{deck}: designed for {res['design']}"
        assert res["scale"] >= 0.95, f"{deck}: shown at {res['scale']:.2f} of its size at 1280x720"


def test_every_flipbook_shows_its_picture_and_slider_together(walked):
    books = [(d, s, b) for d, s in _slides(walked) for b in s["books"]]
    assert books, "no flipbook found in any deck"
    apart = [f"{_where(d, s)}: picture {b['img']}, slider {b['range']}" for d, s, b in books if not b["together"]]
    assert not apart, (f"{len(apart)} of {len(books)} flipbooks do not show picture and slider together on a "
                       f"{SCREEN['width']}x{SCREEN['height']} screen ([left, top, right, bottom]):\n" + "\n".join(apart))


def test_no_text_is_smaller_than_14_px_on_screen(walked):
    small = [f"{_where(d, s)}: {s['smallest']} px, {s['smallestText']!r}" for d, s in _slides(walked)
             if s["smallest"] is not None and s["smallest"] < MIN_TEXT_PX]
    assert not small, f"{len(small)} slides show text under {MIN_TEXT_PX} px:\n" + "\n".join(small)


def test_math_renders_without_errors_or_literal_backslashes(walked):
    for deck, res in walked.items():
        errors, math_errors = res["errors"]
        assert not errors, f"{deck}: JavaScript errors {errors}"
        assert not math_errors, f"{deck}: MathJax errors {math_errors}"
    raw = [f"{_where(d, s)}: {t!r}" for d, s in _slides(walked) for t in s["backslash"]]
    assert not raw, "rendered math shows a backslash (an escape MathJax did not interpret):\n" + "\n".join(raw)


def test_numbers_in_tables_do_not_wrap(walked):
    wrapped = [f"{_where(d, s)}: {t!r}" for d, s in _slides(walked) for t in s["wrapped"]]
    assert not wrapped, "table rows or numbers wrap (or are cut) on screen:\n" + "\n".join(wrapped)


def test_notes_shown_from_disk_keep_the_slide_on_screen(walked):
    views = [(d, n) for d, res in walked.items() for n in res["notes"]]
    assert views, "no slide with speaker notes found"
    cut = [f"{_where(d, {**n, 'cell': '?'})}: slide's left edge at {n['left']} px" for d, n in views if n["left"] < 0]
    hidden = [f"{_where(d, {**n, 'cell': '?'})}: notes box {n['notesBox']}" for d, n in views if not n["shown"]]
    assert not cut, "S (notes on the slide, from disk) pushes the slide off the left edge:\n" + "\n".join(cut)
    assert not hidden, "S did not show the slide's notes on screen:\n" + "\n".join(hidden)


def test_index_counts_every_slide_reveal_counts(walked, deck_dir):
    indexes = {"": (deck_dir / "index.html").read_text(encoding="utf-8")}
    if (deck_dir / "fr" / "index.html").is_file():
        indexes["fr/"] = (deck_dir / "fr" / "index.html").read_text(encoding="utf-8")
    for deck, res in walked.items():
        edition, stem = ("fr/", deck[3:]) if deck.startswith("fr/") else ("", deck)
        m = re.search(rf'href="{re.escape(stem)}\.html">.*?</a>\s*<span class="meta">(\d+) (?:slides|diapositives)',
                      indexes[edition], re.S)
        assert m, f"index.html has no entry for {deck}"
        assert len(res["slides"]) == res["total"], f"{deck}: walked {len(res['slides'])} of {res['total']} slides"
        assert int(m.group(1)) == res["total"], \
            f"index.html says {deck} has {m.group(1)} slides; reveal counts {res['total']} (vertical ones included)"
