#!/usr/bin/env bash
# Makes the Debian bookworm base that drc's images and the bare-machine
# check start from, with no image registry: a minimal root file system
# (mmdebstrap's minbase variant: no compiler, no Node.js, no CA
# certificates) from Debian's mirrors, imported into podman. It is cached:
# the tarball in $DRC_BASE_WORK and the imported image are reused, so only
# the first call takes minutes (about 2); delete both for a fresh base
# (podman rmi localhost/drc-bare-bookworm:minbase).
#
# Needs root, mmdebstrap and podman. Prints the image reference on its last
# line.
#   DRC_BASE_WORK=DIR  where the tarball is kept (default /var/tmp/drc-bare-bookworm)
set -euo pipefail
cd "$(dirname "$0")"
[ "$(id -u)" -eq 0 ] || { echo "base-image: run as root (mmdebstrap, podman)" >&2; exit 1; }
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/containers.conf}
image=localhost/drc-bare-bookworm:minbase
work=${DRC_BASE_WORK:-/var/tmp/drc-bare-bookworm}
tarball=$work/bookworm-minbase.tar

if ! podman image exists "$image"; then
  mkdir -p "$work"
  if [ ! -s "$tarball" ]; then
    echo "base-image: mmdebstrap --variant=minbase bookworm (about 2 minutes)" >&2
    rm -f "$tarball.partial"
    mmdebstrap --quiet --variant=minbase bookworm "$tarball.partial" \
      "deb http://deb.debian.org/debian bookworm main" \
      "deb http://deb.debian.org/debian bookworm-updates main" \
      "deb http://deb.debian.org/debian-security bookworm-security main" >&2
    mv "$tarball.partial" "$tarball"
  fi
  podman import "$tarball" "$image" >/dev/null
fi
echo "$image"
