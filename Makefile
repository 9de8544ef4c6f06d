# glfx course pack. Two commands do everything: `make lab` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.glfx-installed
# make lab NO_BROWSER=1   on a server or a headless machine (prints the URL instead)
NO_BROWSER ?=
PORT ?= 8888
LAB_FLAGS := --notebook-dir=notebooks --port=$(PORT) $(if $(NO_BROWSER),--no-browser --ip=127.0.0.1,)
# containers and class images often run as root, where JupyterLab refuses to start without --allow-root
LAB_FLAGS += $(if $(filter 0,$(shell id -u 2>/dev/null)),--allow-root,)

.PHONY: lab test test-lib test-notebooks test-install bench venv instructor clean po sync-fr

# Each role its own install (README "Two commands", "Grading with nbgrader"):
# - students (make venv, make lab, make test; a hub's single-user servers): the course, its tests and the deck
#   tools, no nbgrader;
# - instructors (make instructor): the same .venv plus nbgrader (the grading extra): generate_assignment,
#   autograde and the formgrader. make test then also runs tests/test_nbgrader.py; CI takes this route.
STUDENT_EXTRAS := test,slides
GRADING_STAMP := $(VENV)/.glfx-grading-installed

venv: $(STAMP)

instructor: $(GRADING_STAMP)

# the Jupyter set-up files are copied into the environment by the install (data-files): a change re-installs
$(STAMP): pyproject.toml $(shell find jupyter-config -name '*.json' 2>/dev/null)
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "glfx needs Python 3.10 or newer; this is " + sys.version.split()[0])'
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV) || { \
	  echo "Could not create $(VENV). On Debian/Ubuntu: sudo apt-get install python3-venv"; exit 1; }
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[$(STUDENT_EXTRAS)]'
	@# make venv used to install nbgrader for everyone: a students' .venv drops it (make instructor's keeps it)
	@if [ ! -e $(GRADING_STAMP) ] && $(BIN)/python -m pip show -q nbgrader >/dev/null 2>&1; then \
	  echo "removing nbgrader from $(VENV): it is the instructor's route now (make instructor)"; \
	  $(BIN)/python -m pip uninstall --quiet -y nbgrader; fi
	@touch $(STAMP)

$(GRADING_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[$(STUDENT_EXTRAS),grading]'
	@touch $@

# make lab LANG=fr   the French edition (notebooks/fr/) with JupyterLab's interface in French. Only a LANG given on
# make's command line counts: the LANG of the environment (en_US.UTF-8, fr_FR.UTF-8, ...) leaves `make lab` English.
# The French interface is a user setting ("locale": "fr_FR") in a settings folder of its own, build/lab-fr/ (made
# from jupyter-config/lab/user-settings-fr/ once, then JupyterLab keeps the French session's choices there).
# (LANG=fr_FR.UTF-8 on the command line counts as fr: the language before any _ or .)
LAB_LANG := $(if $(filter command line,$(origin LANG)),$(firstword $(subst _, ,$(subst ., ,$(LANG)))),en)
LAB_FR_SETTINGS := build/lab-fr/user-settings
LAB_FLAGS_FR := $(subst --notebook-dir=notebooks,--notebook-dir=notebooks/fr,$(LAB_FLAGS)) \
                --LabApp.user_settings_dir=$(LAB_FR_SETTINGS)

lab: $(STAMP)
ifeq ($(LAB_LANG),fr)
	@test -d notebooks/fr || { echo "notebooks/fr/ is missing: the French edition is not in this checkout"; exit 1; }
	mkdir -p $(LAB_FR_SETTINGS) && cp -rn jupyter-config/lab/user-settings-fr/. $(LAB_FR_SETTINGS)/
	GLFX_LANG=fr LANG=fr_FR.UTF-8 $(BIN)/jupyter lab $(LAB_FLAGS_FR)
else ifeq ($(LAB_LANG),en)
	$(BIN)/jupyter lab $(LAB_FLAGS)
else
	@echo "make lab LANG=$(LAB_LANG): valid languages are LANG=en (the default) and LANG=fr"; exit 2
endif

test: test-lib test-notebooks

# two test processes (pytest-xdist): most of a notebook's run is spent waiting on its kernel, so two processes keep
# both cores busy; TEST_JOBS=0 runs everything in one process (tests/conftest.py says how the tests are grouped)
TEST_JOBS ?= 2
XDIST = $(if $(filter 0,$(TEST_JOBS)),,-n $(TEST_JOBS))

test-lib: $(STAMP)
	$(BIN)/python -m pytest $(XDIST) $(if $(XDIST),--dist loadgroup) -m "not browser" tests

test-notebooks: $(STAMP)
	$(BIN)/python -m pytest $(XDIST) $(if $(XDIST),--dist loadfile) --nbval-lax --nbval-current-env -p no:cacheprovider notebooks

# what each install holds and how its JupyterLab starts (tests/test_install.py): in the students' .venv, make lab
# starts without an error and without nbgrader; after make instructor, the formgrader opens a course directory
test-install: $(STAMP)
	$(BIN)/python -m pytest -p no:cacheprovider tests/test_install.py

# the French message catalogue: re-extract the library's messages into lib/glfx/locale/fr/LC_MESSAGES/glfx.po
# (new ones untranslated, tests/test_i18n.py fails until they are translated) and compile glfx.mo
po: $(STAMP)
	$(BIN)/python tools/po.py

# the French edition follows the English one, by cell id: the English code with the French cell's own strings,
# comments and docstrings carried over (new or changed ones listed as English left), metadata copied, new cells
# inserted (marked untranslated), removed ones dropped, stale translations listed with the English diff (README)
sync-fr: $(STAMP)
	$(BIN)/python tools/sync_fr.py notebooks notebooks/fr

bench: $(STAMP)
	$(BIN)/python bench/run.py

clean:
	rm -rf build notebooks/build .pytest_cache

# Instructor editions: offline reveal.js decks (build/slides/index.html) and student notebooks (build/student/)
.PHONY: slides student present
# both editions: the French decks in build/slides/fr/ (built first, so the English index links to them), French
# student notebooks in build/student/fr/
FR_EDITION := $(wildcard notebooks/fr/*.ipynb)
NO_FR = echo "notebooks/fr/ has no notebooks: the French edition is not built"
slides: $(STAMP)
	$(if $(FR_EDITION),$(BIN)/python tools/slides.py notebooks/fr --out build/slides/fr,@$(NO_FR))
	$(BIN)/python tools/slides.py notebooks --out build/slides

student: $(STAMP)
	$(BIN)/python tools/student.py notebooks --out build/student
	$(if $(FR_EDITION),$(BIN)/python tools/student.py notebooks/fr --out build/student/fr,@$(NO_FR))

# the decks on 127.0.0.1 for reveal's speaker view (S), which browsers refuse to file:// pages.
# make present PORT=8001 picks another port (8000 by default: `make lab`'s PORT default, 8888, is not used here)
PRESENT_PORT := $(if $(filter command line environment,$(origin PORT)),$(PORT),8000)
present: $(STAMP)
	$(BIN)/python tools/slides.py --serve --port $(PRESENT_PORT) --out build/slides

# Real-browser tests and the latency benchmark: JupyterLab in headless Chromium (Debian: apt-get install chromium
# chromium-driver), driven by Playwright. Not part of `make test`, which stays the fast suite.
BROWSER_STAMP := $(VENV)/.glfx-browser-installed
.PHONY: test-browser bench-browser
$(BROWSER_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[$(STUDENT_EXTRAS),browser]'
	@touch $@

test-browser: $(BROWSER_STAMP)
	$(BIN)/python -m pytest -p no:cacheprovider -m browser tests
	$(BIN)/python -m pytest -p no:cacheprovider browser

# make bench-browser BENCH_ARGS=--settings   the Jupyter set-up, one setting at a time (browser/README.md)
BENCH_ARGS ?=
bench-browser: $(BROWSER_STAMP)
	$(BIN)/python browser/bench_browser.py $(BENCH_ARGS)

# The class hub (deploy/, README "A whole class"): JupyterHub from PyPI in this .venv, configurable-http-proxy from
# the npm registry in deploy/node_modules (npm ci, pinned by deploy/package-lock.json). make test-hub starts the hub
# on 127.0.0.1 with four test students and stops everything it started; make bench-class prints the sizing table
# (BENCH_CLASS_ARGS='--students 1 2 4 8 --seconds 10 --chapter 00_introduction'). Neither is part of make test.
HUB_STAMP := $(VENV)/.glfx-hub-installed
HUB_PROXY := deploy/node_modules/.bin/configurable-http-proxy
BENCH_CLASS_ARGS ?=
.PHONY: test-hub bench-class hub-deps
$(HUB_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[$(STUDENT_EXTRAS),hub]'
	@touch $@

$(HUB_PROXY): deploy/package.json deploy/package-lock.json
	cd deploy && npm ci --no-audit --no-fund
	@touch $@

hub-deps: $(HUB_STAMP) $(HUB_PROXY)

# timeout: a hung hub fails the run instead of holding CI (the test stops the hub's processes on SIGTERM)
test-hub: hub-deps
	timeout -k 30 480 $(BIN)/python -m pytest -p no:cacheprovider deploy

bench-class: hub-deps
	$(BIN)/python bench/class_hub.py $(BENCH_CLASS_ARGS)
