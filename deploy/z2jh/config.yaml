# Zero to JupyterHub values for the glfx course: a class on Kubernetes (when one machine is not enough).
#   helm upgrade --install glfx jupyterhub/jupyterhub --namespace glfx --create-namespace \
#        --version <a chart release whose JupyterHub is 6.x> --values deploy/z2jh/config.yaml
# The single-user image is built by repo2docker from this repository (README, "A whole class"):
#   repo2docker --no-run --user-name jovyan --target-repo-dir /srv/glfx \
#        --image-name <registry>/glfx-course:<commit> .
# Per-student CPU and memory below come from `make bench-class` (README: the measured table and how it was read).
# Not exercised by make test-hub (no cluster here): the one-machine hub in deploy/jupyterhub_config.py is.

singleuser:
  image:
    name: <registry>/glfx-course        # what repo2docker built and you pushed
    tag: "<commit>"
    pullPolicy: IfNotPresent
  defaultUrl: /lab/tree/glfx-course
  # CPU: a dragging student costs ~25 CPU ms a frame (15 frames/s = 0.4 core); at a few seconds of dragging a
  # minute and ~1 CPU ms/s at rest, the class averages well under 0.1 core a student. The guarantee is what the
  # scheduler packs by, the limit lets one student's frames run at full speed while others rest.
  cpu:
    guarantee: 0.1
    limit: 1
  # memory: ~215 MB resident for a kernel that ran a chapter (USS ~125 MB) plus ~120 MB for the single-user server.
  # The limit is a cgroup's, so it caps the server and all of a student's kernels together: room for two chapters
  # open at once.
  memory:
    guarantee: 512M
    limit: 1536M
  extraEnv:
    LP_NUM_THREADS: "1"          # llvmpipe's rasteriser threads: one per student, as the one-machine hub does
    OMP_NUM_THREADS: "1"
    OPENBLAS_NUM_THREADS: "1"
  # the course notebooks into the student's persistent home on first login, never over their work
  lifecycleHooks:
    postStart:
      exec:
        command:
          - sh
          - -c
          - test -e "$HOME/glfx-course" || cp -r /srv/glfx/notebooks "$HOME/glfx-course"
  storage:
    capacity: 1Gi
  startTimeout: 300

# kernels and servers nobody uses are stopped (jupyterhub-idle-culler, shipped with the chart)
cull:
  enabled: true
  timeout: 3600
  every: 300

scheduling:
  userScheduler:
    enabled: true                # pack students onto few nodes, so idle nodes can be scaled down

hub:
  config:
    JupyterHub:
      # choose the institution's login here (OAuthenticator, LTI, ...); the shared password is for a workshop
      authenticator_class: shared-password
    SharedPasswordAuthenticator:
      user_password: "<the class password, 8 characters or more>"
    Authenticator:
      allow_all: true
