#!/usr/bin/env bash
# The layering rule, checked against the code: every folder is one CMake
# target (a drc_add_layer line of CMakeLists.txt, the one statement of what
# may use what), and a file may include only its own layer and the layers
# its target links, directly or through them. On top of that graph, the
# architecture's own rules:
#   - nothing under clients/ links or includes a server/ layer;
#   - no layer below api/ (solvers/, common/) includes api/;
#   - the store, the pool and the HTTP layer link neither Ipopt nor libsvm.
# Usage: tests/layering_test.sh SOURCE_DIR
set -euo pipefail
root=${1:?usage: layering_test.sh SOURCE_DIR}
cd "$root"

declare -A layer_dir layer_deps dir_layer
while read -r name dir deps; do
  layer_dir[$name]=$dir
  layer_deps[$name]=$deps
  dir_layer[$dir]=$name
done < <(sed -nE 's/^drc_add_layer\(([^)]*)\).*$/\1/p' CMakeLists.txt | sed -E 's/ EXCLUDE .*$//')
((${#layer_dir[@]} > 10)) || { echo "layering: found only ${#layer_dir[@]} drc_add_layer lines"; exit 1; }

# Every layer and external target NAME uses, directly or transitively.
closure() {
  local -A seen=()
  local stack=("$1") current dep
  while ((${#stack[@]})); do
    current=${stack[-1]}
    unset 'stack[-1]'
    for dep in ${layer_deps[$current]:-}; do
      [ -n "${seen[$dep]:-}" ] && continue
      seen[$dep]=1
      stack+=("$dep")
    done
  done
  echo "${!seen[@]}"
}
declare -A allowed
for name in "${!layer_dir[@]}"; do allowed[$name]=" $name $(closure "$name") "; done

# Sets `layer` to the layer whose folder is the longest prefix of PATH, or
# to nothing (memoized by folder: no subshell per include).
declare -A layer_of_folder
layer_of() {
  local path=$1 folder=${1%/*} dir best=""
  if [ -z "${layer_of_folder[$folder]+set}" ]; then
    for dir in "${!dir_layer[@]}"; do
      case "$path" in
        "$dir"/*) ((${#dir} > ${#best})) && best=$dir ;;
      esac
    done
    layer_of_folder[$folder]=${best:+${dir_layer[$best]}}
  fi
  layer=${layer_of_folder[$folder]}
}

failures=0
fail() {
  echo "layering: $*"
  failures=$((failures + 1))
}

# Checks that FILE (a repository path) may include PATH.
check_include() {
  local file=$1 path=$2 own included top layer
  layer_of "$file"
  own=$layer
  [ -n "$own" ] || return 0
  top=${path%%/*}
  [ "$top" != "$path" ] && [ -d "$top" ] || return 0  # a generated or system header
  layer_of "$path"
  included=$layer
  if [ -z "$included" ]; then
    fail "$file ($own) includes $path, which is in no layer"
  elif [[ "${allowed[$own]}" != *" $included "* ]]; then
    fail "$file ($own) includes $path ($included), which $own does not link"
  fi
}

# One grep over the tree: "file:path" per quoted include.
checked=0
while IFS=: read -r file path; do
  check_include "$file" "$path"
  checked=$((checked + 1))
done < <(git ls-files -z '*.h' '*.cc' | xargs -0 grep -HE '^[[:space:]]*#[[:space:]]*include[[:space:]]+"' |
           sed -E 's/^([^:]+):[[:space:]]*#[[:space:]]*include[[:space:]]+"([^"]+)".*$/\1:\2/')
((checked > 500)) || fail "checked only $checked includes"

for name in "${!layer_dir[@]}"; do
  dir=${layer_dir[$name]}
  used=${allowed[$name]}
  if [[ "$dir" == clients/* ]]; then
    for other in $used; do
      [[ "${layer_dir[$other]:-}" == server/* ]] && fail "$name ($dir) links the server layer $other"
    done
  fi
  if [[ "$dir" == solvers/* || "$dir" == common ]]; then
    for other in $used; do
      [[ "${layer_dir[$other]:-}" == api* ]] && fail "$name ($dir) links the api layer $other"
    done
  fi
done
for name in drc_store drc_pool drc_http drc_common; do
  for external in PkgConfig::IPOPT drc_libsvm Eigen3::Eigen; do
    [[ "${allowed[$name]:-}" == *" $external "* ]] && fail "$name links $external"
  done
done

# The checker itself must catch a violation: a solver including the request
# model, and a client including the daemon.
before=$failures
check_include solvers/kernel/probe.cc api/model.h >/dev/null
check_include clients/drc/probe.cc server/daemon/daemon.h >/dev/null
if ((failures - before != 2)); then
  echo "layering: the checker missed a planted violation ($((failures - before)) of 2 found)"
  exit 1
fi
failures=$before

if ((failures)); then
  echo "layering: $failures violations"
  exit 1
fi
echo "layering: ${#layer_dir[@]} layers, $checked includes, each within its layer's links"
