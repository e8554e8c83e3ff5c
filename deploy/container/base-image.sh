#!/usr/bin/env bash
# Makes the Debian bookworm bases that drc's images and the bare-machine
# check start from, with no image registry: minimal root file systems
# (mmdebstrap's minbase variant: no compiler, no Node.js, no CA
# certificates) from Debian's mirrors, imported into podman.
#   base-image.sh          localhost/drc-bare-bookworm:minbase, the bare
#                          machine: what scripts/setup.sh is run on
#   base-image.sh --slim   localhost/drc-bookworm-slim:minbase, the same
#                          packages without their manuals, documentation
#                          (copyright files kept) and translations, which a
#                          runtime image never shows anyone: dpkg is told to
#                          leave them out, for these packages and for every
#                          one installed later (/etc/dpkg/dpkg.cfg.d/)
# Each is cached: its tarball in $DRC_BASE_WORK and the imported image are
# reused, so only the first call takes minutes (about 2); delete both for a
# fresh base (podman rmi IMAGE).
#
# Needs root, mmdebstrap and podman. Prints the image reference on its last
# line.
#   DRC_BASE_WORK=DIR  where the tarballs are kept (default /var/tmp/drc-bare-bookworm)
set -euo pipefail
cd "$(dirname "$0")"
[ "$(id -u)" -eq 0 ] || { echo "base-image: run as root (mmdebstrap, podman)" >&2; exit 1; }
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/containers.conf}
work=${DRC_BASE_WORK:-/var/tmp/drc-bare-bookworm}
case "${1:-}" in
  "")
    image=localhost/drc-bare-bookworm:minbase
    tarball=$work/bookworm-minbase.tar
    options=()
    ;;
  --slim)
    image=localhost/drc-bookworm-slim:minbase
    tarball=$work/bookworm-minbase-slim.tar
    options=(--dpkgopt='path-exclude=/usr/share/man/*'
             --dpkgopt='path-exclude=/usr/share/info/*'
             --dpkgopt='path-exclude=/usr/share/doc/*'
             --dpkgopt='path-include=/usr/share/doc/*/copyright'
             --dpkgopt='path-exclude=/usr/share/locale/*'
             --dpkgopt='path-include=/usr/share/locale/locale.alias')
    ;;
  *) echo "usage: base-image.sh [--slim]" >&2; exit 2 ;;
esac

if ! podman image exists "$image"; then
  mkdir -p "$work"
  # Anything but a non-empty regular file (a directory an old mmdebstrap
  # call left, a partial copy) is made again.
  [ -f "$tarball" ] || rm -rf "$tarball"
  if [ ! -s "$tarball" ]; then
    echo "base-image: mmdebstrap --variant=minbase bookworm ${1:-} (about 2 minutes)" >&2
    rm -rf "$tarball.partial"
    # --format: mmdebstrap reads the format from the target's extension,
    # and ".partial" would make it a directory.
    mmdebstrap --quiet --variant=minbase --format=tar ${options[@]+"${options[@]}"} bookworm "$tarball.partial" \
      "deb http://deb.debian.org/debian bookworm main" \
      "deb http://deb.debian.org/debian bookworm-updates main" \
      "deb http://deb.debian.org/debian-security bookworm-security main" >&2
    mv "$tarball.partial" "$tarball"
  fi
  podman import "$tarball" "$image" >/dev/null
fi
echo "$image"
