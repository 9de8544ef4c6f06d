"""nbgrader configuration for the glfx course: copy this file into your nbgrader course directory.

    cp tools/nbgrader_config.py ~/my-course/            # then, in ~/my-course:
    mkdir -p source/ch01 && cp .../notebooks/01_fog.ipynb source/ch01/
    nbgrader generate_assignment ch01                    # release/ch01/01_fog.ipynb: the student version
    nbgrader autograde ch01                              # grades submitted/<student>/ch01/01_fog.ipynb

The notebooks already carry nbgrader's cell metadata (solution cells, autograded check cells with points) and
mark each answer with ### BEGIN SOLUTION / ### END SOLUTION. The one thing nbgrader does not do by itself is
leave the instructor notes out: the preprocessor below drops every cell marked ``glfx.instructor_note`` (the
decks' speaker notes, ``slideshow.slide_type == "notes"``), so the released notebook is the same as
``make student``'s, cell for cell.
"""
from nbgrader.converters import GenerateAssignment
from nbgrader.preprocessors import NbGraderPreprocessor

c = get_config()  # noqa: F821 -- nbgrader runs this file with get_config defined


class DropInstructorNotes(NbGraderPreprocessor):
    """Leave the instructor notes (glfx.instructor_note, or slide_type notes) out of the released notebook."""

    def preprocess(self, nb, resources):
        def note(cell):
            md = cell.get("metadata", {})
            return bool((md.get("glfx") or {}).get("instructor_note")) or \
                (md.get("slideshow") or {}).get("slide_type") == "notes"

        nb.cells = [cell for cell in nb.cells if not note(cell)]
        return nb, resources


c.GenerateAssignment.preprocessors = [DropInstructorNotes,
                                      *GenerateAssignment.class_traits()["preprocessors"].default()]
