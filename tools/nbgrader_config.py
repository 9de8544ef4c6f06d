"""nbgrader configuration for the glfx course: copy this file into your nbgrader course directory.

    cp tools/nbgrader_config.py ~/my-course/            # then, in ~/my-course:
    mkdir -p source/ch01 && cp .../notebooks/01_fog.ipynb source/ch01/
    nbgrader generate_assignment ch01                    # release/ch01/01_fog.ipynb: the student version
    nbgrader autograde ch01                              # grades submitted/<student>/ch01/01_fog.ipynb
    jupyter lab                                          # Nbgrader > Formgrader: the same course in the browser

The notebooks already carry nbgrader's cell metadata (solution cells, autograded check cells with points) and
mark each answer with ### BEGIN SOLUTION / ### END SOLUTION. Two things nbgrader does not do by itself: leave the
instructor notes out (the preprocessor below drops every cell marked ``glfx.instructor_note``, the decks' speaker
notes, ``slideshow.slide_type == "notes"``), and write the answer's stub in the French edition's language
(``# VOTRE CODE ICI`` in a notebook of notebooks/fr/, whose language cell sets French). So the released notebook
is the same as ``make student``'s, cell for cell, in both editions.
"""
import os
import sys

from nbgrader.converters import GenerateAssignment
from nbgrader.preprocessors import ClearSolutions, NbGraderPreprocessor

c = get_config()  # noqa: F821 -- nbgrader runs this file with get_config defined

COURSE = os.path.dirname(os.path.abspath(__file__))   # this file's folder is the course directory
c.CourseDirectory.root = COURSE


class DropInstructorNotes(NbGraderPreprocessor):
    """Leave the instructor notes (glfx.instructor_note, or slide_type notes) out of the released notebook."""

    def preprocess(self, nb, resources):
        def note(cell):
            md = cell.get("metadata", {})
            return bool((md.get("glfx") or {}).get("instructor_note")) or \
                (md.get("slideshow") or {}).get("slide_type") == "notes"

        nb.cells = [cell for cell in nb.cells if not note(cell)]
        return nb, resources


# the French edition's stub (tools/student.py's CODE_STUBS["fr"]); English notebooks keep nbgrader's own
FRENCH_STUB = "# VOTRE CODE ICI\nraise NotImplementedError()"


class ClearSolutionsInTheNotebooksLanguage(ClearSolutions):
    """nbgrader's ClearSolutions, with the French stub in a notebook whose language cell sets French."""

    def preprocess(self, nb, resources):
        french = any((cell.get("metadata", {}).get("glfx") or {}).get("language_cell")
                     and 'set_language("fr")' in cell.get("source", "") for cell in nb.cells)
        stubs = dict(self.code_stub)
        if french:
            self.code_stub = {**stubs, "python": FRENCH_STUB}
        try:
            return super().preprocess(nb, resources)
        finally:
            self.code_stub = stubs


c.GenerateAssignment.preprocessors = [DropInstructorNotes] + [
    ClearSolutionsInTheNotebooksLanguage if p is ClearSolutions else p
    for p in GenerateAssignment.class_traits()["preprocessors"].default()]

# The formgrader's Manage Assignments page would print the whole loaded configuration as JSON (its `debug`, on by
# default). That configuration holds the Jupyter server's own, where ServerApp.jpserver_extensions is a traitlets
# LazyConfigValue merged from every extension's jupyter_server_config.d file, and the preprocessor classes above:
# neither is JSON, so every visit logged "Formgrader config is not serializable". `nbgrader --debug` or the
# server's log shows the configuration instead.
c.FormgradeExtension.debug = False

# nbgrader's exchange (release / fetch / submit through a shared folder) lives in the course directory: the
# students' installs have no nbgrader, so the course hands out release/ and collects submitted/ itself. Without
# this the formgrader looks for /usr/local/share/nbgrader/exchange and logs that it is unwritable.
c.Exchange.root = os.path.join(COURSE, "exchange")
os.makedirs(c.Exchange.root, exist_ok=True)

# nbgrader runs its database migrations through the `alembic` command of its own environment: find it even when
# the environment is not activated (JupyterLab started as .venv/bin/jupyter lab)
_bin = os.path.dirname(sys.executable)
if _bin not in os.environ.get("PATH", "").split(os.pathsep):
    os.environ["PATH"] = os.pathsep.join([_bin, os.environ.get("PATH", "")])
