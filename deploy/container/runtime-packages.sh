#!/usr/bin/env bash
# Prints, one per line and sorted, the Debian packages that hold the shared
# libraries the given programs load (ldd, then dpkg -S): what the image's
# runtime stage installs, so that it carries the libraries and not their
# headers, the compiler or the build's tools. Fails naming any library that
# no package holds.
# Usage: runtime-packages.sh PROGRAM...
set -euo pipefail
(($#)) || { echo "usage: runtime-packages.sh PROGRAM..." >&2; exit 2; }
mapfile -t libraries < <(ldd "$@" | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u)
((${#libraries[@]})) || { echo "runtime-packages: ldd found no shared library in $*" >&2; exit 1; }
# With /usr merged, ldd may name /lib/... where dpkg recorded /usr/lib/...
# (or the other way round), or a soname link where dpkg recorded its
# target: each library is looked up under every one of these names.
candidates=()
for library in "${libraries[@]}"; do
  candidates+=("$library" "/usr$library" "${library#/usr}" "$(readlink -f "$library")")
done
# dpkg -S prints "package[:arch][, package...]: path" for each name it knows.
owners=$(dpkg -S "${candidates[@]}" 2>/dev/null || true)
for library in "${libraries[@]}"; do
  resolved=$(readlink -f "$library")
  owner=$(awk -v a="$library" -v b="/usr$library" -v c="${library#/usr}" -v d="$resolved" '
    { path = $NF; if (path == a || path == b || path == c || path == d) { sub(/:[^:]*$/, ""); print; exit } }' <<<"$owners")
  [ -n "$owner" ] || { echo "runtime-packages: no Debian package holds $library" >&2; exit 1; }
  tr ',' '\n' <<<"$owner" | sed 's/^ *//; s/:.*//'
done | sort -u
