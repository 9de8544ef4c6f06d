"""Build shim: everything is configured in pyproject.toml; this only makes editable installs install data files.

`pip install -e .` (the Makefile's and the conda route's install) builds an editable wheel with setuptools'
editable_wheel command, which installs a category of non-Python files only when the distribution answers
``has_<category>()``: for data files it asks ``has_data()``, a method setuptools' Distribution does not have
(it has ``has_data_files()``), so an editable install silently leaves out the ``data-files`` of pyproject.toml:
here the course's Jupyter set-up (jupyter-config/). A regular wheel installs them; this makes both agree.
"""
from setuptools import setup
from setuptools.dist import Distribution


class DataFilesDistribution(Distribution):
    """A Distribution whose editable install also copies the data files into the environment."""

    def has_data(self):
        return self.has_data_files()


setup(distclass=DataFilesDistribution)
