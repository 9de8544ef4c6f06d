# conda route: conda env create -f environment.yml && conda activate glfx
# The pins are the same as pyproject.toml's (tests/test_packaging.py checks it). This is the students' environment
# (and the hub image's, built by repo2docker): it has no nbgrader. Instructors add it in the activated environment
# with pip install -e '.[grading]' (pyproject's grading extra).
name: glfx
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - numpy=2.4.6
  - matplotlib=3.11.2
  - jupyterlab=4.6.7
  - ipykernel=7.4.0
  - ipywidgets=8.1.9
  - pillow=13.0.0
  - pytest=9.2.0
  - pytest-xdist=3.9.0
  - psutil=7.2.2
  - pyyaml=6.0.4
  - tornado=6.6.2
  - babel=2.19.0
  - nbconvert=7.18.0
  - pip:
      - moderngl==5.13.0
      - glcontext==3.1.0
      - PyOpenGL==3.1.10
      - ipyevents==2.0.4
      - jupyter_rfb==1.0.2
      - anywidget==0.11.0
      - simplejpeg==1.9.0
      - nbval==0.11.0
      - sphinx-revealjs==3.2.1
      - jupyter-server-mathjax==0.2.6
      - playwright==1.66.0
      - jupyterhub==6.1.1
      - websocket-client==1.9.2
      - jupyterlab-language-pack-fr-FR==4.5.post3
      - -e .
