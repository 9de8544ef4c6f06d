"""The course's message catalogue: labels, titles, status lines and errors in the student's language.

Python's gettext, domain ``glfx``, catalogue ``glfx/locale/<lang>/LC_MESSAGES/glfx.po`` (compiled to ``glfx.mo``
by ``make po``, which also re-extracts the message ids from the library with Babel). English is the default;
``glfx.set_language("fr")`` or the environment variable ``GLFX_LANG=fr`` (read at import) switch to French.

``_(message)`` translates now; ``N_(message)`` only marks a string defined at import time (a table, a default
label) so extraction finds it, and the code that shows it passes it through ``_()`` then. Messages with values use
``{name}`` placeholders and ``.format(...)`` after translation, so the message id stays constant.

The catalogue holds the library's words only: the notebooks call no translation function, each edition's code
cells carry their own language's strings and comments (notebooks/ English, notebooks/fr/ French).
"""
import gettext
import os
import pathlib
import warnings

DOMAIN = "glfx"
LOCALE_DIR = pathlib.Path(__file__).resolve().parent / "locale"
LANGUAGES = ("en", "fr")          # en: the source language (no catalogue needed)
ENV_VAR = "GLFX_LANG"

_state = {"language": "en", "translations": gettext.NullTranslations()}


def N_(message: str) -> str:
    """Marks a message for extraction without translating it (strings defined at import time)."""
    return message


def _(message: str) -> str:
    """The message in the current language (the English text itself when there is no translation)."""
    return _state["translations"].gettext(message)


def language() -> str:
    """The current language code: "en" or "fr"."""
    return _state["language"]


def set_language(lang: str) -> str:
    """Chooses the language of the library's messages: "en" (the default) or "fr"; returns the language set."""
    code = str(lang).strip().lower() if isinstance(lang, str) else lang
    if code not in LANGUAGES:
        raise ValueError(_("unknown language {lang!r}; valid languages: {valid}").format(
            lang=lang, valid=", ".join(LANGUAGES)))
    if code == "en":
        translations = gettext.NullTranslations()
    else:
        translations = gettext.translation(DOMAIN, localedir=str(LOCALE_DIR), languages=[code])
    _state.update(language=code, translations=translations)
    return code


def _from_environment() -> None:
    """Applies GLFX_LANG when set; an invalid value warns (naming the valid ones) and keeps English."""
    value = os.environ.get(ENV_VAR, "").strip()
    if not value:
        return
    try:
        set_language(value)
    except ValueError:
        warnings.warn(_("{var}={value!r} is not a glfx language; valid values: {valid}. Messages stay in English.")
                      .format(var=ENV_VAR, value=value, valid=", ".join(LANGUAGES)), stacklevel=2)


_from_environment()
