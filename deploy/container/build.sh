#!/usr/bin/env bash
# Builds drcd's image with podman from deploy/container/Containerfile and
# tags it localhost/drcd:VERSION (CMake's project version) and
# localhost/drcd:latest; prints the image reference on its last line.
#
# No image registry is reachable from drc's machines: the bases are Debian
# bookworm's minimal root file system made by mmdebstrap, as it is for the
# build and without manuals, documentation and translations for the runtime
# (deploy/container/base-image.sh, cached after their first 2 minutes each). The
# build context is the files Git tracks, as they are in the working tree
# (`git add` a new file to build it), not the build trees beside them. A ccache directory
# on the host is mounted into the build, so a rebuild compiles only what
# changed; podman reuses the installation layer until scripts/setup.sh
# changes. Needs root, podman, runc and mmdebstrap (scripts/setup.sh
# --deploy installs them).
#
# Environment:
#   DRC_IMAGE_CCACHE=DIR   the build's ccache (default /var/tmp/drc-image-ccache)
#   DRC_IMAGE_CCACHE_SIZE  its size limit (default 2G)
#   DRC_IMAGE_NAME=NAME    the image's name (default localhost/drcd)
#   DRC_IMAGE_EXTRA_CA=FILE  CA certificates (PEM) that the network between
#                          here and npm's registry re-signs HTTPS with (a
#                          TLS-inspecting proxy), for the build stage's npm ci
#                          only (mounted, never in an image). Default:
#                          $NODE_EXTRA_CA_CERTS when that is set.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
[ "$(id -u)" -eq 0 ] || { echo "build: run as root (podman, mmdebstrap)" >&2; exit 1; }
for tool in podman runc mmdebstrap git; do
  command -v "$tool" >/dev/null || { echo "build: $tool is missing (scripts/setup.sh --deploy installs it)" >&2; exit 1; }
done
export CONTAINERS_CONF=$repo/deploy/container/containers.conf

version=$(sed -n 's/^project(drc VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
[ -n "$version" ] || { echo "build: no project version in CMakeLists.txt" >&2; exit 1; }
name=${DRC_IMAGE_NAME:-localhost/drcd}
ccache_dir=${DRC_IMAGE_CCACHE:-/var/tmp/drc-image-ccache}
mkdir -p "$ccache_dir"

base=$(deploy/container/base-image.sh | tail -n 1)
runtime_base=$(deploy/container/base-image.sh --slim | tail -n 1)

context=$(mktemp -d)
trap 'rm -rf "$context"' EXIT
# Only the files Git tracks (as they are in the working tree): an untracked
# file, such as a tokens file beside the manifests, never enters the build.
git ls-files -z --cached | tar --null --files-from=- --ignore-failed-read -cf - | tar -xf - -C "$context"

extra_ca=()
extra_ca_file=${DRC_IMAGE_EXTRA_CA:-${NODE_EXTRA_CA_CERTS:-}}
if [ -n "$extra_ca_file" ]; then
  [ -r "$extra_ca_file" ] || { echo "build: cannot read the extra CA file $extra_ca_file" >&2; exit 1; }
  extra_ca=(--volume "$extra_ca_file:/drc-extra-ca.pem:ro" --build-arg NPM_EXTRA_CA=/drc-extra-ca.pem)
fi

echo "build: $name:$version from $base (runtime: $runtime_base)" >&2
start=$(date +%s)
# --format docker: OCI image configs have no HEALTHCHECK. Host network for
# the RUN steps: apt-get reaches Debian's mirrors directly. podman's progress
# goes to stderr, so that the last line of stdout is the image's name.
podman build --format docker --network host --layers \
  --build-arg BASE="$base" --build-arg RUNTIME_BASE="$runtime_base" --build-arg VERSION="$version" \
  --volume "$ccache_dir:/ccache" --build-arg CCACHE_MAXSIZE="${DRC_IMAGE_CCACHE_SIZE:-2G}" ${extra_ca[@]+"${extra_ca[@]}"} \
  --file "$context/deploy/container/Containerfile" \
  --tag "$name:$version" --tag "$name:latest" "$context" >&2
size=$(podman image inspect --format '{{.Size}}' "$name:$version")
echo "build: $name:$version built in $(($(date +%s) - start)) s, $((size / 1000000)) MB" >&2
echo "$name:$version"
