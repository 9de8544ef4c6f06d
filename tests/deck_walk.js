// Walks every slide (and sub-slide) of the reveal.js deck open in this page and measures what a projector shows.
// Loaded by tests/test_decks_browser.py; returns a Promise of {total, slides: [...]} (one entry a slide).
async () => {
  const MIN_TEXT = 14;
  const frame = () => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
  const queue = () => new Promise((r) => (window.MathJax && MathJax.Hub ? MathJax.Hub.Queue(() => r()) : r()));
  // MathJax re-typesets a slide when it is shown: wait until every formula of the slide has its rendered frame
  async function mathIdle(slide) {
    await queue();
    for (let k = 0; slide && k < 100; k++) {
      const scripts = slide.querySelectorAll('script[type^="math/tex"]');
      const done = Array.from(scripts).every((s) => document.getElementById(s.id + "-Frame"));
      if (done) return;
      await new Promise((r) => setTimeout(r, 50));
    }
  }
  const NUMBER = /^[\s\u2212+-]*[\d.,\s\u202f]*\d[\d.,\u202f]*\s*(%|px|ms|MB|KB|B|x|×)?\s*$/;
  const cfg = Reveal.getConfig();
  Reveal.configure({ transition: "none", backgroundTransition: "none" });

  function visible(el) {
    const s = getComputedStyle(el);
    return s.display !== "none" && s.visibility !== "hidden" && el.getClientRects().length > 0;
  }
  function inViewport(rect) {
    return rect.top >= -1 && rect.left >= -1 && rect.bottom <= innerHeight + 1 && rect.right <= innerWidth + 1
      && rect.width > 0 && rect.height > 0;
  }
  function box(rect) {
    return [Math.round(rect.left), Math.round(rect.top), Math.round(rect.right), Math.round(rect.bottom)];
  }

  function measure(slide, h, v) {
    const scale = Reveal.getScale();
    const out = { h, v, cell: slide.getAttribute("data-glfx-cell"), height: slide.scrollHeight,
                  design: cfg.height, scrolls: slide.classList.contains("glfx-scroll"),
                  books: [], smallest: null, smallestText: "", backslash: [], wrapped: [],
                  notes: !!slide.querySelector("aside.notes") };
    // the content's own height, not the section box (reveal may stretch it): the lowest bottom of its children
    const top = slide.getBoundingClientRect().top;
    let bottom = 0;
    slide.querySelectorAll(":scope > *").forEach((el) => {
      if (el.tagName === "ASIDE" || !visible(el)) return;
      bottom = Math.max(bottom, (el.getBoundingClientRect().bottom - top) / scale);
    });
    out.content = Math.round(bottom);
    out.shrunk = slide.querySelectorAll("img[data-glfx-height]").length;  // figures glfxFit made smaller
    // nothing reaches past the screen's right edge (or its left one)
    out.wide = [];
    slide.querySelectorAll("*").forEach((el) => {
      if (out.wide.length >= 3 || el.closest("aside.notes") || !visible(el)) return;
      const r = el.getBoundingClientRect();
      if (r.width > 0 && (r.right > innerWidth + 1 || r.left < -1)) {
        out.wide.push(el.tagName.toLowerCase() + "." + String(el.className).split(" ")[0] + " " + JSON.stringify(box(r)));
      }
    });
    slide.querySelectorAll(".glfx-flipbook").forEach((book) => {
      // the picture: the viewport player's canvas once its module ran, else the still <img>
      const img = book.querySelector("canvas.glfx-flipbook-view") || book.querySelector("img"),
            range = book.querySelector("input[type=range]");
      const ri = img.getBoundingClientRect(), rr = range.getBoundingClientRect();
      out.books.push({ img: box(ri), range: box(rr), together: inViewport(ri) && inViewport(rr) });
    });
    // smallest text on screen: every element that holds text of its own (math scripts are MathJax's, not ours)
    const walker = document.createTreeWalker(slide, NodeFilter.SHOW_TEXT);
    for (let n = walker.nextNode(); n; n = walker.nextNode()) {
      if (!n.textContent.trim()) continue;
      const el = n.parentElement;
      if (!el || el.closest("aside.notes, script, style, .MathJax_Preview") || !visible(el)) continue;
      let sizeEl = el.closest(".MathJax, .MathJax_Display");
      sizeEl = sizeEl ? (sizeEl.classList.contains("MathJax_Display") ? sizeEl.querySelector(".MathJax") || sizeEl : sizeEl) : el;
      const px = parseFloat(getComputedStyle(sizeEl).fontSize) * scale;
      if (out.smallest === null || px < out.smallest) { out.smallest = Math.round(px * 10) / 10; out.smallestText = n.textContent.trim().slice(0, 40); }
    }
    slide.querySelectorAll(".MathJax, .MathJax_Display, .MathJax_SVG").forEach((m) => {
      if (m.textContent.indexOf("\\") >= 0) out.backslash.push(m.textContent.slice(0, 60));
    });
    slide.querySelectorAll("td, th").forEach((cell) => {
      const text = cell.textContent.trim();
      if (!text || !NUMBER.test(text) || !visible(cell)) return;
      const range = document.createRange();
      range.selectNodeContents(cell);
      const tops = new Set(Array.from(range.getClientRects()).filter((r) => r.width > 0).map((r) => Math.round(r.top)));
      if (tops.size > 1) out.wrapped.push(text);
    });
    // printed text: never cut at the right; a printed table (2+ lines in columns) must not wrap either
    slide.querySelectorAll(".jp-OutputArea-output pre").forEach((pre) => {
      if (!visible(pre)) return;
      const lines = pre.textContent.replace(/\n$/, "").split("\n");
      const table = lines.length >= 2 && lines.filter((l) => /\S {2,}\S/.test(l)).length >= 2 && /\d/.test(pre.textContent);
      const range = document.createRange();
      range.selectNodeContents(pre);
      const tops = new Set(Array.from(range.getClientRects()).filter((r) => r.width > 0).map((r) => Math.round(r.top)));
      const cut = pre.scrollWidth > pre.clientWidth + 1;
      if ((table && tops.size > lines.length) || cut) out.wrapped.push(lines[0].trim().slice(0, 60) + (cut ? " (cut)" : ""));
    });
    return out;
  }

  await mathIdle();
  const result = { total: Reveal.getTotalSlides(), design: [cfg.width, cfg.height], scale: Reveal.getScale(),
                   slides: [] };
  const stacks = Reveal.getHorizontalSlides();
  for (let h = 0; h < stacks.length; h++) {
    const subs = stacks[h].querySelectorAll(":scope > section");
    const count = subs.length || 1;
    for (let v = 0; v < count; v++) {
      Reveal.slide(h, v);
      await frame();
      await mathIdle(Reveal.getCurrentSlide());
      await frame();
      result.slides.push(measure(Reveal.getCurrentSlide(), h, v));
    }
  }
  // notes from disk (S): the slide must keep its left edge on screen, and the notes must show
  const withNotes = result.slides.filter((s) => s.notes);
  result.notes = [];
  function notesView(s) {
    const slide = Reveal.getCurrentSlide();
    const notes = document.querySelector(".reveal .speaker-notes");
    let left = slide.getBoundingClientRect().left;
    slide.querySelectorAll(":scope > *").forEach((el) => {
      if (el.tagName !== "ASIDE" && visible(el)) left = Math.min(left, el.getBoundingClientRect().left);
    });
    const nr = notes ? notes.getBoundingClientRect() : null;
    return { h: s.h, v: s.v, left: Math.round(left),
             shown: !!(notes && visible(notes) && notes.textContent.trim() && nr && inViewport(nr)),
             notesBox: nr ? box(nr) : null };
  }
  if (withNotes.length) {
    // S pressed on a slide (no navigation after it), then every slide with notes while they stay on
    Reveal.slide(withNotes[0].h, withNotes[0].v);
    await frame();
    Reveal.triggerKey(83);
    await new Promise((r) => setTimeout(r, 800));  // the notes panel slides in with a CSS transition
    result.notes.push(notesView(withNotes[0]));
    for (const s of withNotes) {
      Reveal.slide(s.h, s.v);
      await frame();
      await mathIdle(Reveal.getCurrentSlide());
      await frame();
      result.notes.push(notesView(s));
    }
    Reveal.triggerKey(83);
  }
  return result;
}
