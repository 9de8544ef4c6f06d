"""A code cell's words apart from its code: its string literals and comments, for the course's two editions.

The English notebooks (notebooks/) and the French ones (notebooks/fr/) run the same code; each edition has its own
language's string literals, comments and docstrings. tokenize tells them apart:

- ``skeleton(source)``: the cell without its comments, docstrings and string literals (and without the line
  breaks inside brackets, so a longer French string may wrap its call differently). Both editions have the same
  skeleton, cell by cell (tests/test_editions_fr.py).
- ``analyse(source).words``: every string literal (implicit concatenations as one) and every comment block
  (consecutive whole-line comments, or one comment after code), each with its place: the n-th literal; a comment
  block by the code token it stands before (or after, on the same line).
- ``carry(before, french, after)``: the French cell for a changed English cell. ``before`` is the English cell as
  it was when ``french`` was written: its literals and comments are paired with the French ones by place, and
  every literal or comment of ``after`` that ``before`` had (same text) gets its French; a new or changed one is
  left in English, listed, for a translator.
- ``english_left(english, french)``: the words a person reads (comments, docstrings, printed and plotted strings)
  that the French cell still has in the English twin's text.

IPython magics (``%matplotlib inline``, ``!ls``) are code: they are compared as they are.
"""
from __future__ import annotations

import ast
import difflib
import io
import re
import tokenize
from dataclasses import dataclass, field

MAGIC = ("%", "!")
# where a literal is shown to a person: print(...), matplotlib's and PIL's text calls, an assert's message, and these
# keywords (the course's show(..., titles=...), label= of a draw or a plot)
LABEL_CALLS = {"set_title", "set_xlabel", "set_ylabel", "set_label", "suptitle", "text", "annotate", "legend",
               "print", "show", "display", "HTML", "Markdown"}
SHOWN_KEYWORDS = {"title", "titles", "label", "labels", "xlabel", "ylabel", "caption", "description", "text"}
# names, dotted names, keyword=value settings, GL names, symbols, calls: code, not words
CODE_WORD = re.compile(r"\b\w+(?:\.\w+)+\b|\b\w+=\S*|\b(?:\w*_\w*|gl\w+|[A-Z0-9]{2,}\w*|alpha|max|min)\b|\b\w+\(\)?")
# words spelled the same in both editions' outputs: the French edition keeps them (an identical literal made of
# these and of code is no English left)
SAME_WORDS = {"stencil", "pixel", "pixels", "alpha", "fragment", "fragments", "texture", "textures", "mipmaps",
              "z-fighting", "fighting", "billboard", "billboards", "offset", "sprite", "sprites", "culling", "blending",
              "clip", "fog", "glass", "pass", "passes", "shadow", "shadows", "cos", "sin", "tan", "exp", "exp2",
              "normal", "distance", "position", "total", "max", "min", "source", "destination", "radial",
              "couleur", "vs", "ref", "mask", "func", "zpass", "zfail", "fail", "bits", "rgb", "rgba", "ndc"}


def _letters(text: str) -> list:
    """The words a person reads in a text: placeholders, code names and symbols removed."""
    bare = CODE_WORD.sub(" ", re.sub(r"\{[^}]*\}", " ", text))
    return re.findall(r"[A-Za-zÀ-ÿœŒæÆ][A-Za-zÀ-ÿœŒæÆ'-]{2,}", bare)


def has_words(text: str) -> bool:
    """True when a text holds a word for a person (three letters or more that are no code name or symbol)."""
    return bool(_letters(text))


def foreign_words(text: str) -> list:
    """Its words that the French edition would not keep as they are (SAME_WORDS aside)."""
    return [w for w in _letters(text) if w.lower() not in SAME_WORDS]


@dataclass(frozen=True)
class Word:
    """A string literal or a comment block of a cell: its source text and its place."""
    kind: str          # "string" or "comment"
    text: str          # the source text: a literal with its prefix and quotes; comment lines joined by newlines
    start: int         # offsets into the cell's source
    end: int
    key: tuple         # ("string", skeleton index) or ("line" | "inline", anchor skeleton index, n-th there)
    prose: bool        # words a person reads: a comment or docstring with words, a shown literal or a sentence
    line: int          # its first line (1-based), for messages

    @property
    def anchor(self) -> int:
        return self.key[1]

    def value(self) -> str:
        """What a person reads: the literal's text (placeholders kept), or the comment without its '#'."""
        if self.kind == "comment":
            return " ".join(line.lstrip("#").strip() for line in self.text.splitlines())
        return literal_text(self.text)


@dataclass
class Cell:
    source: str
    magics: tuple           # the IPython magic and shell lines, as they are
    tokens: tuple           # the code's tokens, a literal as ("STR", its f-string fields), no comment or NL
    words: list = field(default_factory=list)

    @property
    def skeleton(self) -> tuple:
        return self.magics + self.tokens

    def strings(self) -> list:
        return [w for w in self.words if w.kind == "string"]

    def comments(self) -> list:
        return [w for w in self.words if w.kind == "comment"]


def literal_text(text: str) -> str:
    """The characters of a literal's source text (an f-string's fields kept as {...}), or the text itself."""
    try:
        node = ast.parse("(" + text + ")", mode="eval").body
    except SyntaxError:
        return text
    if isinstance(node, ast.Constant):
        return node.value if isinstance(node.value, str) else repr(node.value)
    if isinstance(node, ast.JoinedStr):
        return "".join(v.value if isinstance(v, ast.Constant) else "{" + ast.unparse(v.value) + "}"
                       for v in node.values)
    return text


def _fields(text: str) -> tuple:
    """The skeleton's view of a literal: bytes or not, and an f-string's fields (in any order: a translation may
    move them)."""
    try:
        node = ast.parse("(" + text + ")", mode="eval").body
    except SyntaxError:
        return ("?",)
    exprs = []
    for n in ast.walk(node):
        if isinstance(n, ast.FormattedValue):
            exprs.append(ast.unparse(n.value))
    is_bytes = isinstance(node, ast.Constant) and isinstance(node.value, bytes)
    return ("bytes",) if is_bytes else tuple(sorted(exprs))


def _blanked(source: str) -> str:
    """The source with IPython magic and shell lines turned into blanks of the same length (offsets kept)."""
    out = []
    for line in source.splitlines(keepends=True):
        body = line.rstrip("\r\n")
        out.append(" " * len(body) + line[len(body):] if body.lstrip().startswith(MAGIC) else line)
    return "".join(out)


def _offsets(source: str) -> list:
    starts, pos = [0], 0
    for line in source.splitlines(keepends=True):
        pos += len(line)
        starts.append(pos)
    return starts


def _parents(tree) -> dict:
    parents = {}
    for node in ast.walk(tree):
        for child in ast.iter_child_nodes(node):
            parents[child] = node
    return parents


def _call_name(call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


# through these a literal is still what its parent makes of it ("a" + b, ("x", "y"), "n = {n}".format(n=n))
_TRANSPARENT = (ast.Tuple, ast.List, ast.Set, ast.BinOp, ast.IfExp, ast.Starred, ast.JoinedStr, ast.FormattedValue)


def _literal_role(node, parents) -> str:
    """'code' (a key, a compared or passed value), 'shown' (printed, a title, an assert's message, a docstring) or
    'other' (anything else: a sentence in it still counts as words)."""
    child, parent = node, parents.get(node)
    while parent is not None:
        if isinstance(parent, ast.Dict):
            if any(k is child for k in parent.keys):
                return "code"
        elif isinstance(parent, ast.Attribute) and parent.attr in ("format", "ljust", "rjust", "center", "upper",
                                                                   "lower", "capitalize", "strip"):
            call = parents.get(parent)
            if isinstance(call, ast.Call) and call.func is parent:
                child, parent = call, parents.get(call)
                continue
            return "other"
        elif not isinstance(parent, _TRANSPARENT):
            break
        child, parent = parent, parents.get(parent)
    if parent is None:
        return "other"
    if isinstance(parent, ast.Expr):
        return "shown"                        # a docstring, or a string statement (the cell shows its last value)
    if isinstance(parent, ast.Assert):
        return "shown" if parent.msg is child else "code"
    if isinstance(parent, (ast.Subscript, ast.Compare)):
        return "code"
    if isinstance(parent, ast.keyword):
        return "shown" if parent.arg in SHOWN_KEYWORDS else "code"
    if isinstance(parent, ast.Call) and isinstance(parent.func, ast.Attribute) and parent.func.attr in (
            "get", "setdefault", "pop") and child in parent.args:
        return "code"                         # a key or a default value: kw.get("order", "back to front")
    if isinstance(parent, ast.Call):
        name = _call_name(parent)
        if child in parent.args and (name in LABEL_CALLS or isinstance(parents.get(parent), ast.Raise)):
            return "shown"
    if isinstance(parent, ast.Raise):
        return "shown"
    return "other"


def analyse(source: str) -> Cell | None:
    """The cell's skeleton and words; None when it is not Python that tokenize and ast can read."""
    blank = _blanked(source)
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(blank).readline))
        tree = ast.parse(blank)
    except (tokenize.TokenError, IndentationError, SyntaxError):
        return None
    starts = _offsets(source)
    at = lambda pos: starts[pos[0] - 1] + pos[1]                          # noqa: E731  (row, col) -> offset
    lines = source.splitlines()
    # the literal nodes by where they start (outermost first: ast.walk goes breadth first)
    nodes = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.Constant, ast.JoinedStr)) and (isinstance(node, ast.JoinedStr)
                                                                or isinstance(node.value, (str, bytes))):
            row = node.lineno
            col = len(lines[row - 1].encode("utf-8")[: node.col_offset].decode("utf-8", "replace"))
            nodes.setdefault((row, col), node)
    parents = _parents(tree)

    skeleton, words, code_rows = [], [], set()
    magics = [line.strip() for line in source.splitlines() if line.lstrip().startswith(MAGIC)]
    i, pending = 0, None          # pending: a string group being gathered: [start, end]
    comment_blocks = []           # [kind, anchor, [tokens]]

    def close_string():
        nonlocal pending
        if pending is None:
            return
        start, end = pending
        text = source[at(start):at(end)]
        node = nodes.get(start)
        role = _literal_role(node, parents) if node is not None else "other"
        value = literal_text(text)
        prose = role != "code" and has_words(value) and (role == "shown" or len(_letters(value)) >= 2)
        words.append(Word("string", text, at(start), at(end), ("string", len(skeleton)), prose, start[0]))
        skeleton.append(("STR", _fields(text)))
        code_rows.update(range(start[0], end[0] + 1))
        pending = None

    depth = 0
    while i < len(tokens):
        tok = tokens[i]
        name = tokenize.tok_name[tok.type]
        if name in ("ENCODING", "ENDMARKER"):
            i += 1
            continue
        if name in ("STRING", "FSTRING_START") or depth:
            if name == "FSTRING_START":
                depth += 1
            elif name == "FSTRING_END":
                depth -= 1
            if pending is None:
                pending = [tok.start, tok.end]
            else:
                pending[1] = tok.end
            i += 1
            continue
        if name == "NL":
            i += 1
            continue
        if name == "COMMENT":
            close_string()
            inline = tok.start[0] in code_rows
            last = comment_blocks[-1] if comment_blocks else None
            if (not inline and last is not None and last[0] == "line" and last[1] == len(skeleton)
                    and last[2][-1].start[0] == tok.start[0] - 1 and last[2][-1].start[1] == tok.start[1]):
                last[2].append(tok)
            else:
                comment_blocks.append(["inline" if inline else "line", len(skeleton), [tok]])
            i += 1
            continue
        close_string()
        if name in ("NEWLINE", "INDENT", "DEDENT"):
            skeleton.append((name, ""))
        else:
            skeleton.append((name, tok.string))
            code_rows.update(range(tok.start[0], tok.end[0] + 1))
        i += 1
    close_string()

    seen = {}
    for kind, anchor, toks in comment_blocks:
        n = seen.get((kind, anchor), 0)
        seen[(kind, anchor)] = n + 1
        text = "\n".join(t.string for t in toks)
        value = " ".join(t.string.lstrip("#").strip() for t in toks)
        words.append(Word("comment", text, at(toks[0].start), at(toks[-1].end), (kind, anchor, n), has_words(value),
                          toks[0].start[0]))
    words.sort(key=lambda w: w.start)
    return Cell(source, tuple(magics), tuple(skeleton), words)


def skeleton(source: str) -> tuple:
    """The cell's code without comments, docstrings and string literals (the source itself if it is no Python)."""
    cell = analyse(source)
    return cell.skeleton if cell is not None else (source,)


def _index_map(a: Cell, b: Cell) -> dict:
    """Skeleton index of a -> index of b where the two skeletons match (the ends of matching runs too)."""
    if a.tokens == b.tokens:
        return {k: k for k in range(len(a.tokens) + 1)}
    out = {}
    matcher = difflib.SequenceMatcher(None, a.tokens, b.tokens, autojunk=False)
    for i, j, size in matcher.get_matching_blocks():
        for k in range(size + 1):
            out.setdefault(i + k, j + k)
    return out


def pair(a: Cell, b: Cell) -> list:
    """[(word of a, word of b)] for the words at the same place in both cells (the code that surrounds them
    matched: all of it when the skeletons are equal)."""
    index = _index_map(a, b)
    by_key = {w.key: w for w in b.words}
    out = []
    for w in a.words:
        mapped = index.get(w.key[1])
        if mapped is None:
            continue
        other = by_key.get((w.key[0], mapped, *w.key[2:]))
        if other is not None and other.kind == w.kind:
            out.append((w, other))
    return out


def _normal(text: str) -> str:
    return " ".join(text.split())


def _comment_lines(text: str) -> list:
    return [line.strip() for line in text.splitlines()]


def _render(target: Cell, replace: dict) -> str:
    """target's source with some of its words replaced: {word: new text} (a comment's lines re-indented)."""
    out, pos = [], 0
    for w in sorted(replace, key=lambda w: w.start):
        new = replace[w]
        if w.kind == "comment":
            line_start = target.source.rfind("\n", 0, w.start) + 1
            indent = target.source[line_start:w.start]
            indent = indent if not indent.strip() else " " * len(indent)
            new = ("\n" + indent).join(_comment_lines(new))
        out += [target.source[pos:w.start], new]
        pos = w.end
    out.append(target.source[pos:])
    return "".join(out)


@dataclass
class Carried:
    """The French cell made for a changed English one: its source and the English words left in it."""
    source: str
    left: list          # [Word of the English cell] still in English in source (new or changed since translated)
    kept: list          # [(English word, French text)] carried over


def carry(before: str | None, french: str, after: str) -> Carried | None:
    """The French for the English cell ``after``, from ``french`` (the translation of ``before``).

    With ``before`` (the English text ``french`` translates), every literal or comment of ``after`` that
    ``before`` had gets the French that stood at its place. Without it (None: not found), the French words are
    carried by place from ``french`` to ``after`` directly (the caller then has them checked: an English literal
    may have changed under its French). None when a cell is no Python."""
    a, f = analyse(after), analyse(french)
    if a is None or f is None:
        return None
    if before is not None:
        b = analyse(before)
        if b is None:
            return None
        strings, comments = {}, {}
        for en, fr in pair(b, f):
            if en.kind == "string":
                strings.setdefault(en.text, fr.text)
            else:
                comments.setdefault(_normal(en.text), fr.text)
        replace, kept, left = {}, [], []
        for w in a.words:
            new = strings.get(w.text) if w.kind == "string" else comments.get(_normal(w.text))
            if new is None:
                if w.prose:
                    left.append(w)
                continue
            if new != w.text:
                replace[w] = new
            kept.append((w, new))
        return Carried(_render(a, replace), left, kept)
    replace, kept = {}, []
    for en, fr in pair(a, f):
        if fr.text != en.text:
            replace[en] = fr.text
        kept.append((en, fr.text))
    done = {id(w) for w, _ in kept}
    left = [w for w in a.words if w.prose and id(w) not in done]
    return Carried(_render(a, replace), left, kept)


def english_left(english: str, french: str) -> list:
    """[(line, what)] of the English twin's words a person reads that the French cell still has as they are, or
    whose place has no French (a comment the French cell lacks). [] when the skeletons differ (reported apart)."""
    en, fr = analyse(english), analyse(french)
    if en is None or fr is None or en.skeleton != fr.skeleton:
        return []
    found = []
    paired = {id(e): f for e, f in pair(en, fr)}
    for w in en.words:
        if not w.prose:
            continue
        other = paired.get(id(w))
        if other is None:
            found.append((w.line, f"no French for the comment {w.value()!r}" if w.kind == "comment"
                          else f"no French for {w.text}"))
            continue
        same = _normal(other.text) == _normal(w.text) if w.kind == "comment" else other.text == w.text
        if same and foreign_words(w.value()):
            found.append((other.line, f"still English: {w.text.splitlines()[0][:90]}"))
    return found


def calls(source: str, name: str) -> list:
    """[line] of every call of the function ``name`` (a bare name) in a cell (magics skipped)."""
    try:
        tree = ast.parse(_blanked(source))
    except SyntaxError:
        return []
    return sorted(n.lineno for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
                  and n.func.id == name)
