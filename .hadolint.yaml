# hadolint Dockerfile (make lint). Every rule ignored here says why.
ignored:
  # Pin versions in apt-get install: Debian's security updates replace the one package we
  # install (libosmesa6) within a stable release and drop the old version from the mirror,
  # so a pin would break rebuilds. The base image tag fixes the Debian release; the Python
  # dependencies are pinned in requirements.lock.
  - DL3008
failure-threshold: info
