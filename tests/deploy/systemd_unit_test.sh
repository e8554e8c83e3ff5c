#!/usr/bin/env bash
# deploy/systemd/ checked: the unit drcd.service, its drop-in
# drcd.service.d/network.conf (serving beyond loopback) and drcd.env.
#   1. `cmake --install` into a scratch root puts drcd, drc and drc-dds in
#      /usr/local/bin, where the unit's ExecStart names drcd.
#   2. `systemd-analyze verify --root` on that root (with the host's vendor
#      units, for the targets the unit names), without and with the
#      drop-in, prints nothing: it exits 0 on a misspelled directive or a
#      bad value and only says so, so any output fails.
#   3. `systemd-analyze security --offline=true`: the exposure score is at
#      most 1.0 (1.1 with the drop-in, which opens the IP allow list).
#   4. Both checks catch a broken unit: mutated copies (a misspelled
#      directive, a bad value, an unknown system call group, a missing
#      binary, the hardening removed) must fail them.
#   5. drcd.env names every DRCD_* setting of `drcd --help`, commented out,
#      with drcd's default, drcd accepts them all, and TimeoutStopSec
#      exceeds the default shutdown grace period.
#   6. With strace (skipped without it, or without ptrace): drcd, run as an
#      unprivileged user when root, through a controller's create and
#      steps, a tightening, an experiment and SIGTERM, makes only system
#      calls the unit's SystemCallFilter allows, opens only sockets of its
#      RestrictAddressFamilies, maps nothing writable and executable
#      (MemoryDenyWriteExecute) and creates or writes files only in its
#      data dir (ProtectSystem=strict).
#   7. As root where PID 1 is not systemd (a container, a CI VM): the unit
#      itself, run by a private systemd, PID 1 of its own PID, mount,
#      network, UTS, IPC and cgroup namespaces (the host's /etc, /run,
#      /tmp, /var, /usr/local and cgroup mounts covered by private ones,
#      its cgroups under one of the test's own): drcd is started only on
#      its READY=1 (Type=notify) with its STATUS, runs sandboxed (dynamic
#      user, no capabilities, seccomp, no new privileges, files 0600),
#      steps a controller, is restarted after kill -9 with its store
#      intact, stops on SIGTERM with STOPPING=1, exit 0 and no worker left;
#      with the drop-in it reads its tokens from a credential (401 without
#      one) and answers on a non-loopback address, which the unit's own IP
#      allow list (localhost) then drops. A test drop-in only drops the
#      default dependencies, so that the private systemd starts nothing
#      but drcd (no journald, udev, sysctl or tmpfiles acting on the host;
#      checked), and sends drcd's output to a file.
# DRC_TEST_PRIVATE_SYSTEMD=0 skips stage 7, =1 makes it required (default:
# run it where it can run, else say why not).
# Usage: tests/deploy/systemd_unit_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "${1:?usage: systemd_unit_test.sh BUILD_DIR SOURCE_DIR}" && pwd)
source=$(cd "${2:?usage: systemd_unit_test.sh BUILD_DIR SOURCE_DIR}" && pwd)
deploy=$source/deploy/systemd
work=$(mktemp -d)
max_exposure=1.0
max_exposure_network=1.1

strace_pid=""
unshare_pid=""
pid1=""
cgroup_dirs=()
cleanup() {
  if [ -n "$strace_pid" ]; then
    pkill -KILL -P "$strace_pid" 2>/dev/null || true
    kill -KILL "$strace_pid" 2>/dev/null || true
    wait "$strace_pid" 2>/dev/null || true
  fi
  if [ -n "$unshare_pid" ]; then
    # PID 1 of the namespaces takes every process of them with it.
    if [ -n "$pid1" ]; then kill -KILL "$pid1" 2>/dev/null || true; fi
    kill -KILL "$unshare_pid" 2>/dev/null || true
    wait "$unshare_pid" 2>/dev/null || true
  fi
  local dir process
  for dir in ${cgroup_dirs[@]+"${cgroup_dirs[@]}"}; do
    # Whatever is still in the test's cgroups (a PID 1 never found, its
    # children) is the test's own: killed, so that nothing outlives it.
    while read -r process; do kill -KILL "$process" 2>/dev/null || true; done \
      < <(find "$dir" -name cgroup.procs -exec cat {} + 2>/dev/null)
  done
  for dir in ${cgroup_dirs[@]+"${cgroup_dirs[@]}"}; do
    # Empty once the kernel has reaped the namespaces' processes.
    for _ in $(seq 1 50); do
      [ -d "$dir" ] || break
      find "$dir" -depth -type d -exec rmdir {} + 2>/dev/null || sleep 0.1
    done
  done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP PIPE

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
note() { echo "systemd unit [${SECONDS}s]: $*"; }

if ! command -v systemd-analyze >/dev/null; then
  # CI installs it (scripts/setup.sh --deploy): there its absence fails.
  [ "${CI:-}" = true ] && fail "no systemd-analyze (Debian's systemd package; scripts/setup.sh --deploy)"
  echo "systemd unit: skipped: no systemd-analyze (scripts/setup.sh --deploy installs it)"
  exit 77
fi
for file in drcd.service drcd.service.d/network.conf drcd.env; do
  [ -f "$deploy/$file" ] || fail "deploy/systemd/$file is missing"
done
unit=$deploy/drcd.service

# ---- 1. the installed tree ---------------------------------------------------
root=$work/root
DESTDIR=$root cmake --install "$build" --prefix /usr/local >"$work/install.log" 2>&1 ||
  fail "cmake --install failed: $(cat "$work/install.log")"
for program in drcd drc drc-dds; do
  [ -x "$root/usr/local/bin/$program" ] || fail "cmake --install put no $program in /usr/local/bin"
done
[ "$(sed -n 's/^ExecStart=//p' "$unit")" = /usr/local/bin/drcd ] || fail "ExecStart is not /usr/local/bin/drcd"
drcd=$root/usr/local/bin/drcd
vendor=""
for dir in /usr/lib/systemd/system /lib/systemd/system; do
  if [ -f "$dir/sysinit.target" ]; then vendor=$dir; break; fi
done
[ -n "$vendor" ] || fail "no vendor unit directory with sysinit.target"
mkdir -p "$root/usr/lib/systemd" "$root/etc/systemd/system"
cp -a "$vendor" "$root/usr/lib/systemd/system"
cp "$unit" "$root/etc/systemd/system/drcd.service"
# The same root with the drop-in (a hard-linked copy: cheap).
network_root=$work/network-root
cp -al "$root" "$network_root"
mkdir "$network_root/etc/systemd/system/drcd.service.d"
cp "$deploy/drcd.service.d/network.conf" "$network_root/etc/systemd/system/drcd.service.d/"
note "installed drcd, drc and drc-dds under $root/usr/local/bin; vendor units from $vendor"

# ---- 2. and 3. verify and the security review -------------------------------
# Sets verify_output; true when verify exits 0 and prints nothing.
verify_clean() {
  local status=0
  verify_output=$(cd "$work" && systemd-analyze verify --root="$1" drcd.service 2>&1) || status=$?
  [ "$status" = 0 ] && [ -z "$verify_output" ]
}
# Sets exposure (the overall score) and security_output.
review() {
  security_output=$(cd "$work" && systemd-analyze security --offline=true --root="$1" drcd.service 2>&1) ||
    fail "systemd-analyze security failed: $security_output"
  exposure=$(sed -n 's/.*Overall exposure level for drcd\.service: \([0-9.]*\).*/\1/p' <<<"$security_output")
  [ -n "$exposure" ] || fail "no overall exposure in: $security_output"
}
at_most() { awk -v value="$1" -v limit="$2" 'BEGIN { exit !(value <= limit) }'; }

verify_clean "$root" || fail "systemd-analyze verify drcd.service: $verify_output"
verify_clean "$network_root" || fail "systemd-analyze verify drcd.service with network.conf: $verify_output"
note "systemd-analyze verify: no warning, without and with network.conf"
review "$root"
note "exposure $exposure (at most $max_exposure); what is left:"
{ grep '✗' <<<"$security_output" || true; } | sed 's/^/  /'
at_most "$exposure" "$max_exposure" || fail "exposure $exposure exceeds $max_exposure"
review "$network_root"
note "exposure with network.conf $exposure (at most $max_exposure_network)"
at_most "$exposure" "$max_exposure_network" || fail "exposure with network.conf $exposure exceeds $max_exposure_network"

# ---- 4. the checks catch a broken unit --------------------------------------
# mutant NAME SED_SCRIPT: a copy of the root whose unit is the shipped one
# edited by SED_SCRIPT (which must change it). Sets mutant_root.
mutant() {
  mutant_root=$work/mutant-$1
  cp -al "$root" "$mutant_root"
  rm "$mutant_root/etc/systemd/system/drcd.service"
  sed -E "$2" "$unit" >"$mutant_root/etc/systemd/system/drcd.service"
  ! cmp -s "$unit" "$mutant_root/etc/systemd/system/drcd.service" || fail "mutation $1 changed nothing"
}
mutant misspelled 's/^ProtectSystem=/ProtectSytem=/'
verify_clean "$mutant_root" && fail "verify passed a misspelled directive"
mutant bad-value 's/^Type=notify$/Type=notifyy/'
verify_clean "$mutant_root" && fail "verify passed Type=notifyy"
mutant syscall-group 's/^(SystemCallFilter=~.*)@resources/\1@resourcez/'
verify_clean "$mutant_root" && fail "verify passed an unknown system call group"
mutant missing-binary 's|^ExecStart=.*|ExecStart=/usr/local/bin/drcd-absent|'
verify_clean "$mutant_root" && fail "verify passed an ExecStart that does not exist"
mutant unhardened '/^(DynamicUser|ProtectSystem|PrivateDevices|CapabilityBoundingSet|SystemCallFilter|RestrictAddressFamilies)=/d'
verify_clean "$mutant_root" || fail "the unhardened mutant should still verify: $verify_output"
review "$mutant_root"
at_most "$exposure" "$max_exposure" && fail "the unhardened unit's exposure $exposure passes the threshold"
note "mutants caught: misspelled directive, bad value, unknown syscall group, missing binary, hardening removed ($exposure)"

# ---- 5. drcd.env and the unit against drcd's settings -----------------------
help=$("$drcd" --help)
variables=$(grep -o '\[DRCD_[A-Z_]*\]' <<<"$help" | tr -d '[]')
[ "$(wc -w <<<"$variables")" -ge 15 ] || fail "drcd --help lists only: $variables"
env_file=$deploy/drcd.env
uncommented=$(grep -nE '^[^#[:space:]]' "$env_file" || true)
[ -z "$uncommented" ] || fail "drcd.env sets something (it must only show the defaults): $uncommented"
while read -r name; do
  grep -qx "$name" <<<"$variables" || fail "drcd.env names $name, which drcd does not read"
done < <(sed -nE 's/^#?(DRCD_[A-Z_]+)=.*/\1/p' "$env_file")
assignments=()
for name in $variables; do
  [ "$(grep -c "^#$name=" "$env_file")" = 1 ] || fail "drcd.env must show #$name=DEFAULT exactly once"
  values=$(sed -n "s/^#$name=//p" "$env_file")
  # The word after "default " in the help text, without its punctuation.
  line=$(grep -F "[$name]" <<<"$help")
  expected=$(sed -n 's/.* default \([^ ]*\).*/\1/p' <<<"$line" | sed 's/[;:,]$//')
  [ "$name" = DRCD_DATA_DIR ] && expected=/var/lib/drcd  # the unit's, not drcd's ./drcd-data
  [ "$values" = "$expected" ] || fail "drcd.env shows $name=$values, drcd's default is '$expected'"
  assignments+=("$name=$values")
done
grep -qx 'Environment=DRCD_DATA_DIR=%S/drcd' "$unit" && grep -qx 'StateDirectory=drcd' "$unit" ||
  fail "the unit must put DRCD_DATA_DIR in its state directory, %S/drcd"
env -i PATH="$PATH" "${assignments[@]}" "$drcd" --version >/dev/null || fail "drcd refuses drcd.env's defaults"
grace_ms=$(sed -n 's/.*--shutdown-grace-ms MS *default \([0-9]*\).*/\1/p' <<<"$help")
stop_us=$(systemd-analyze timespan "$(sed -n 's/^TimeoutStopSec=//p' "$unit")" | awk '$1 ~ /s:$/ && $2 ~ /^[0-9]+$/ {print $2; exit}')
[ -n "$grace_ms" ] && [ -n "$stop_us" ] || fail "cannot read the grace period ($grace_ms) or TimeoutStopSec ($stop_us)"
((stop_us > grace_ms * 1000)) || fail "TimeoutStopSec ($stop_us us) must exceed DRCD_SHUTDOWN_GRACE_MS ($grace_ms ms)"
note "drcd.env: all $(wc -w <<<"$variables") settings with drcd's defaults, accepted; TimeoutStopSec $((stop_us / 1000000)) s > grace $((grace_ms / 1000)) s"

# ---- the unit's sandbox, as the shell reads it -------------------------------
# The system calls of a filter expression (groups expanded), one a line.
expand_syscalls() {
  systemd-analyze syscall-filter 2>/dev/null | awk -v wanted="$*" '
    /^@/ { group = $1; next }
    /^[[:space:]]+[@a-z0-9_]/ && group != "" { members[group] = members[group] " " $1 }
    function expand(name,   parts, count, i) {
      if (name in seen) return
      seen[name] = 1
      if (substr(name, 1, 1) != "@") { print name; return }
      if (!(name in members)) { print "unknown-group:" name; return }
      count = split(members[name], parts, " ")
      for (i = 1; i <= count; i++) expand(parts[i])
    }
    END { n = split(wanted, names, " "); for (i = 1; i <= n; i++) expand(names[i]) }' | sort -u
}
# What the SystemCallFilter lines of unit file $1 allow, into
# $work/allowed: the first is an allow list, then each ~ line removes and
# each other line adds.
allowed_syscalls() {
  local first=1 line
  : >"$work/allowed"
  while read -r line; do
    if [ "${line:0:1}" = "~" ]; then
      expand_syscalls "${line:1}" >"$work/filter"
      comm -23 "$work/allowed" "$work/filter" >"$work/next"
    else
      ((first)) || fail "SystemCallFilter: only the first line may be an allow list here"
      expand_syscalls "$line" | sort -u - "$work/allowed" >"$work/next"
    fi
    mv "$work/next" "$work/allowed"
    first=0
  done < <(sed -n 's/^SystemCallFilter=//p' "$1")
  grep -q unknown-group "$work/allowed" && fail "SystemCallFilter names an unknown group"
  [ -s "$work/allowed" ] || fail "the unit allows no system call"
}
# What of $work/drcd-trace unit file $1 would refuse, one line each: system
# calls its SystemCallFilter denies, socket families its
# RestrictAddressFamilies denies.
sandbox_violations() {
  allowed_syscalls "$1"
  local denied family restricted
  denied=$(comm -23 "$work/used" "$work/allowed" | tr '\n' ' ')
  [ -z "$denied" ] || echo "SystemCallFilter denies (EPERM) what drcd calls: $denied"
  restricted=" $(sed -n 's/^RestrictAddressFamilies=//p' "$1") "
  for family in $families; do
    [[ "$restricted" == *" $family "* ]] || echo "RestrictAddressFamilies denies the $family sockets drcd opens"
  done
}

# ---- 6. drcd's own system calls, sockets, mappings and writes ---------------
examples=$source/examples
step_u() { jq -r '.u[0]' "$1"; }
# In CI (scripts/setup.sh --deploy installs strace) the check is required:
# it is what shows that the unit's filter allows every call drcd makes.
if ! command -v strace >/dev/null; then
  [ "${CI:-}" = true ] && fail "no strace in CI (scripts/setup.sh --deploy installs it)"
  note "SKIPPED the strace check: no strace (apt-get install strace)"
elif ! strace -f -qq -o /dev/null true 2>/dev/null; then
  [ "${CI:-}" = true ] && fail "ptrace is not permitted in CI: the strace check cannot run"
  note "SKIPPED the strace check: ptrace is not permitted here"
else
  data=$work/trace-data
  mkdir "$data"
  runner=()
  if [ "$(id -u)" = 0 ]; then
    # As the unit runs it: not root (DynamicUser), no capability, no new
    # privileges (SQLite, for one, calls fchown only as root).
    chmod 0711 "$work"
    chown 65534:65534 "$data"
    runner=(setpriv --reuid=65534 --regid=65534 --clear-groups --inh-caps=-all --bounding-set=-all --no-new-privs)
  fi
  (umask 0077 && exec strace -f -qq -s 4096 -o "$work/trace" ${runner[@]+"${runner[@]}"} "$drcd" --listen 127.0.0.1:0 \
    --data-dir "$data" --dds-domain $((150 + $$ % 80)) 2>"$work/trace-drcd.log") &
  strace_pid=$!
  port=""
  for _ in $(seq 1 600); do
    port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/trace-drcd.log")
    [ -n "$port" ] && break
    kill -0 "$strace_pid" 2>/dev/null || fail "drcd under strace exited: $(tail -5 "$work/trace-drcd.log")"
    sleep 0.1
  done
  [ -n "$port" ] || fail "drcd under strace did not listen within 60 s"
  base=http://127.0.0.1:$port
  post() { curl -sS -m 120 -o "$work/body" -w '%{http_code}' -H 'Content-Type: application/json' "$@"; }
  [ "$(post --data-binary "@$examples/controller-pexp.json" "$base/v1/controllers")" = 201 ] || fail "create: $(cat "$work/body")"
  id=$(jq -r .id "$work/body")
  for step in 0 1; do
    [ "$(post -d '{"x": [10, 0]}' "$base/v1/controllers/$id/step")" = 200 ] || fail "step $step: $(cat "$work/body")"
  done
  [ "$(post --data-binary "@$examples/tighten-kernel.json" "$base/v1/tighten")" = 200 ] || fail "tighten: $(cat "$work/body")"
  [ "$(post --data-binary "@$examples/experiment-small.json" "$base/v1/experiments")" = 202 ] ||
    fail "experiment: $(cat "$work/body")"
  experiment=$(jq -r .id "$work/body")
  for _ in $(seq 1 240); do
    state=$(curl -sS -m 60 "$base/v1/experiments/$experiment" | jq -r .status)
    [ "$state" = "done" ] && break
    sleep 0.5
  done
  [ "$state" = "done" ] || fail "the experiment under strace is $state after 120 s"
  curl -sS -m 60 -o /dev/null "$base/metrics" || fail "metrics"
  drcd_pid=$(pgrep -P "$strace_pid" -x drcd || true)
  [ -n "$drcd_pid" ] || fail "no drcd process under strace"
  kill -TERM "$drcd_pid"
  wait "$strace_pid" || fail "drcd under strace exited with $? after SIGTERM: $(tail -5 "$work/trace-drcd.log")"
  strace_pid=""
  # From drcd's exec on (before it: setpriv's own calls).
  awk -v drcd="$drcd" 'index($0, "execve(\"" drcd "\"") { on = 1 } on' "$work/trace" >"$work/drcd-trace"
  [ -s "$work/drcd-trace" ] || fail "no execve of drcd in the trace"
  sed -E 's/^[0-9]+ +//' "$work/drcd-trace" |
    sed -nE 's/^([a-z0-9_]+)\(.*/\1/p; s/^<\.\.\. ([a-z0-9_]+) resumed>.*/\1/p' | sort -u >"$work/used"
  families=$(sed -nE 's/.*socket(pair)?\((AF_[A-Z0-9]+),.*/\2/p' "$work/drcd-trace" | sort -u | tr '\n' ' ')
  # (Redirected, not $(...): a failure inside must end the test.)
  sandbox_violations "$unit" >"$work/violations"
  [ ! -s "$work/violations" ] || fail "$(cat "$work/violations")"
  # The checker catches a unit that would break drcd: one without fork and
  # clone (@process) and without netlink sockets must be refused twice.
  sed -E 's/^(RestrictAddressFamilies=.*) AF_NETLINK/\1/; s/^(SystemCallFilter=~.*)$/\1 @process/' "$unit" >"$work/breaking.service"
  sandbox_violations "$work/breaking.service" >"$work/violations"
  [ "$(grep -c '' "$work/violations")" = 2 ] || fail "the trace check missed a breaking filter: '$(cat "$work/violations")'"
  wx=$(grep -E 'mmap\(.*PROT_WRITE\|PROT_EXEC|mmap\(.*PROT_EXEC\|PROT_WRITE|(pkey_)?mprotect\(.*PROT_EXEC' "$work/drcd-trace" || true)
  [ -z "$wx" ] || fail "drcd maps memory that MemoryDenyWriteExecute refuses: $(head -3 <<<"$wx")"
  writes=$(grep -E '(open|openat)\(.*O_(WRONLY|RDWR|CREAT)|(mkdir|mkdirat|unlink|unlinkat|rename|renameat|renameat2|rmdir)\(' "$work/drcd-trace" |
    grep -oE '"/[^"]*"' | tr -d '"' | grep -vE "^($data(/|$)|/dev/null$)" | sort -u || true)
  [ -z "$writes" ] || fail "drcd writes outside its data dir (read-only under ProtectSystem=strict): $writes"
  note "strace: $(wc -l <"$work/used") system calls, all allowed; sockets ${families% }; no W+X mapping;" \
    "writes only in the data dir; a filter without @process and AF_NETLINK caught"
fi

# ---- 7. the unit run by a private systemd -----------------------------------
systemd_binary=""
for candidate in /usr/lib/systemd/systemd /lib/systemd/systemd; do
  if [ -x "$candidate" ]; then systemd_binary=$candidate; break; fi
done
why_not=""
if [ "${DRC_TEST_PRIVATE_SYSTEMD:-}" = 0 ]; then
  why_not="DRC_TEST_PRIVATE_SYSTEMD=0"
elif [ "$(id -u)" != 0 ]; then
  why_not="not root (namespaces and a systemd of its own)"
elif [ -z "$systemd_binary" ]; then
  why_not="no /usr/lib/systemd/systemd"
elif [ "$(cat /proc/1/comm)" = systemd ]; then
  why_not="PID 1 is systemd: a private one would nest in its cgroup tree without delegation"
elif ! grep -qw overlay /proc/filesystems; then
  why_not="no overlay file system (for a private /etc)"
elif ! command -v nsenter >/dev/null || ! unshare --pid --fork --mount --net --uts --ipc --cgroup --mount-proc true 2>/dev/null; then
  why_not="cannot make PID, mount, network, UTS, IPC and cgroup namespaces"
fi
if [ -n "$why_not" ]; then
  [ "${DRC_TEST_PRIVATE_SYSTEMD:-}" = 1 ] && fail "DRC_TEST_PRIVATE_SYSTEMD=1 but: $why_not"
  note "SKIPPED the run under a private systemd: $why_not"
  note "OK"
  exit 0
fi

# What the private systemd's namespaces see of this test: $work as /run/work.
mkdir "$work/files"
cp "$unit" "$deploy/drcd.env" "$deploy/drcd.service.d/network.conf" "$work/files/"
cp "$examples/controller-pexp.json" "$work/files/"
: >"$work/console.log"
: >"$work/drcd.log"
cat >"$work/pid1.sh" <<'EOF'
# PID 1 of the new namespaces: private mounts over the host's, then systemd.
set -euo pipefail
systemd=$1
work=$2
mount -t tmpfs -o mode=0755 tmpfs /run
mkdir -p /run/work /run/etc/upper /run/etc/work
mount --bind "$work" /run/work
# The host's /etc, with this namespace's changes kept in /run; a /var and
# a /tmp of its own.
mount -t overlay overlay -o lowerdir=/etc,upperdir=/run/etc/upper,workdir=/run/etc/work /etc
mount -t tmpfs -o mode=0755 tmpfs /etc/systemd/system
mount -t tmpfs -o mode=1777 tmpfs /tmp
mount -t tmpfs -o mode=0755 tmpfs /var
mkdir -m 1777 /var/tmp
mkdir /var/lib /var/log /var/cache
ln -s ../run /var/run
ln -s ../run/lock /var/lock
# The cgroup file systems mounted again from inside the cgroup namespace,
# so that their root is the test's cgroup: the host's mounts show the
# whole tree, where systemd would make its slices at the real root.
cgroup_mounts=$(awk '$0 ~ / - cgroup2? / { split($0, halves, " - "); split(halves[2], fs, " "); print $5, fs[1], fs[3] }' /proc/self/mountinfo)
if [ "$(stat -f -c %T /sys/fs/cgroup)" = cgroup2fs ]; then
  mount -t cgroup2 cgroup2 /sys/fs/cgroup
else
  mount -t tmpfs -o mode=0755 tmpfs /sys/fs/cgroup
  while read -r point type options; do
    mkdir -p "$point"
    if [ "$type" = cgroup2 ]; then
      mount -t cgroup2 cgroup2 "$point"
    else
      mount -t cgroup -o "$(sed 's/^rw,//' <<<"$options")" cgroup "$point"
    fi
  done <<<"$cgroup_mounts"
fi
# /usr/local as `cmake --install` made it; the console is script's pty
# (systemd logs to the console, and in a container only to a terminal).
mount --bind /run/work/root/usr/local /usr/local
mount --bind "$(tty)" /dev/console
install -m 0644 /run/work/files/drcd.service /etc/systemd/system/drcd.service
install -d /etc/drcd /etc/systemd/system/drcd.service.d
install -m 0644 /run/work/files/drcd.env /etc/drcd/drcd.env
cat >/etc/systemd/system/drcd.service.d/zz-test.conf <<'CONF'
[Unit]
DefaultDependencies=no
[Service]
StandardOutput=append:/run/work/drcd.log
StandardError=append:/run/work/drcd.log
CONF
cat >/etc/systemd/system/drc-test.target <<'CONF'
[Unit]
Description=drcd alone
Requires=drcd.service
After=drcd.service
CONF
# Shared within this namespace (none is a peer of the host's mounts): the
# mounts systemd makes in a unit's namespace, like its credentials,
# propagate back to PID 1's.
mount --make-rshared /
exec "$systemd" --system --unit=drc-test.target --log-target=console --log-level=debug --show-status=no
EOF

# A cgroup of its own in every hierarchy (the root of the private systemd's
# cgroup namespace, where it makes its slices and scopes), removed at exit.
while IFS=: read -r _ controllers path; do
  if [ -n "$controllers" ]; then
    base=/sys/fs/cgroup/${controllers#name=}
  elif [ -f /sys/fs/cgroup/cgroup.controllers ]; then
    base=/sys/fs/cgroup
  else
    base=/sys/fs/cgroup/unified
  fi
  [ -d "$base$path" ] || continue
  dir=$base${path%/}/drc-systemd-test-$$
  mkdir "$dir" || fail "cannot make the cgroup $dir"
  cgroup_dirs+=("$dir")
  # A cgroup-v1 cpuset takes no process before it has CPUs and memory nodes.
  for file in cpuset.cpus cpuset.mems; do
    if [ -f "$dir/$file" ]; then cat "$base$path/$file" >"$dir/$file"; fi
  done
done </proc/self/cgroup
((${#cgroup_dirs[@]})) || fail "found no cgroup hierarchy"
# script(1) gives systemd a terminal for its console: its log lands in
# console.log.
(
  for dir in "${cgroup_dirs[@]}"; do echo "$BASHPID" >"$dir/cgroup.procs" || fail "cannot enter $dir"; done
  exec script -q -f -e -c "exec unshare --pid --fork --kill-child --mount --uts --ipc --net --cgroup --mount-proc \
    --propagation private env -i container=drc-systemd-test PATH=/usr/sbin:/usr/bin:/sbin:/bin \
    bash $work/pid1.sh $systemd_binary $work" "$work/console.log"
) </dev/null >"$work/launcher.log" 2>&1 &
unshare_pid=$!
inside() { nsenter -t "$pid1" -a "$@"; }
property() { inside systemctl show -p "$1" --value drcd; }
private_fail() {
  echo "drcd's output:" >&2
  tail -20 "$work/drcd.log" >&2
  echo "the private systemd's log (drcd.service):" >&2
  { grep drcd "$work/console.log" || true; } | tail -20 >&2
  fail "$@"
}
# Waits (60 s at most) until drcd.service is active, which for Type=notify
# means systemd got READY=1.
wait_active() {
  local state=""
  for _ in $(seq 1 600); do
    state=$(property ActiveState 2>/dev/null || true)
    [ "$state" = active ] && return 0
    case "$state" in
      failed | auto-restart) private_fail "drcd.service failed: $(property Result)" ;;
    esac
    [ "$(property SubState 2>/dev/null)" = auto-restart ] && private_fail "drcd.service failed: $(property Result)"
    sleep 0.1
  done
  private_fail "drcd.service is '$state' after 60 s"
}
# curl inside the namespaces; sets code, the body in $work/body.
call() { code=$(inside curl -sS -m 60 -o /run/work/body -w '%{http_code}' "$@") || private_fail "curl $*"; }
# The processes under PID $1, depth first.
descendants() {
  local child
  for child in $(pgrep -P "$1" || true); do
    echo "$child"
    descendants "$child"
  done
}
for _ in $(seq 1 100); do
  pid1=""
  for candidate in $(descendants "$unshare_pid"); do
    if [ "$(cat "/proc/$candidate/comm" 2>/dev/null)" = systemd ]; then pid1=$candidate; break; fi
  done
  [ -n "$pid1" ] && break
  kill -0 "$unshare_pid" 2>/dev/null || fail "the private systemd did not start: $(cat "$work/launcher.log" "$work/console.log")"
  sleep 0.1
done
[ -n "$pid1" ] || fail "the private systemd did not start: $(cat "$work/launcher.log" "$work/console.log")"
wait_active
main=$(property MainPID)
status_text=$(property StatusText)
[ "$status_text" = "listening on 127.0.0.1:8080, 2 workers" ] || private_fail "STATUS is '$status_text'"
grep -qF "drcd.service: Got notification message from PID $main (READY=1, STATUS=$status_text)" "$work/console.log" ||
  private_fail "systemd logged no READY=1 from drcd's main process $main"
note "private systemd: drcd.service active on READY=1 from PID $main, status '$status_text'"
# Nothing else was started (no journald, udev, sysctl or tmpfiles: they
# would act on the host's kernel and /var/log).
others=$(inside systemctl list-units --type=service --all --state=active,activating,deactivating,failed --no-legend --plain |
  awk '{print $1}' | grep -vx drcd.service || true)
[ -z "$others" ] || private_fail "the private systemd runs more than drcd: $others"

# The sandbox as the kernel reports it for drcd.
inside cat "/proc/$main/status" >"$work/status"
field() { awk -v name="$1:" '$1 == name {print $2}' "$work/status"; }
[ "$(field Uid)" != 0 ] || private_fail "drcd runs as root"
[ "$(field NoNewPrivs)" = 1 ] || private_fail "NoNewPrivs is $(field NoNewPrivs)"
[ "$(field Seccomp)" = 2 ] || private_fail "no seccomp filter (Seccomp $(field Seccomp))"
[ "$(field CapBnd)" = 0000000000000000 ] || private_fail "capability bounding set $(field CapBnd)"
[ "$(field CapEff)" = 0000000000000000 ] || private_fail "effective capabilities $(field CapEff)"

call -X POST -H 'Content-Type: application/json' --data-binary @/run/work/files/controller-pexp.json \
  http://127.0.0.1:8080/v1/controllers
[ "$code" = 201 ] || private_fail "create: $code $(cat "$work/body")"
id=$(jq -r .id "$work/body")
call -X POST -H 'Content-Type: application/json' -d '{"x": [10, 0]}' "http://127.0.0.1:8080/v1/controllers/$id/step"
[ "$code" = 200 ] && [ "$(jq -r .status "$work/body")" = optimal ] || private_fail "step: $code $(cat "$work/body")"
awk -v u="$(step_u "$work/body")" 'BEGIN { exit !(u > -1.57115 && u < -1.57105) }' ||
  private_fail "the README's first step is u = -1.5711, got $(step_u "$work/body")"
modes=$(inside find /var/lib/private/drcd -type f -printf '%m %p\n')
[ -n "$modes" ] || private_fail "no store files in /var/lib/private/drcd"
grep -qv '^600 ' <<<"$modes" && private_fail "the store's files are not 0600 (UMask=0077): $modes"
note "private systemd: sandboxed (uid $(field Uid), no capabilities, seccomp, no new privileges), stepped u = $(step_u "$work/body"), store files 0600"

# kill -9: Restart=on-failure brings drcd back with its store.
inside kill -KILL "$main"
for _ in $(seq 1 300); do
  [ "$(property NRestarts)" = 1 ] && [ "$(property ActiveState)" = active ] && break
  sleep 0.1
done
[ "$(property NRestarts)" = 1 ] && [ "$(property ActiveState)" = active ] || private_fail "drcd was not restarted after kill -9"
call -X POST -H 'Content-Type: application/json' -d '{"x": [9, -1]}' "http://127.0.0.1:8080/v1/controllers/$id/step"
[ "$code" = 200 ] && [ "$(jq -r .step "$work/body")" = 1 ] || private_fail "step after the restart: $code $(cat "$work/body")"
main=$(property MainPID)
note "private systemd: restarted after kill -9 (PID $main), the controller's next step is 1"

# systemctl stop: SIGTERM to drcd, STOPPING=1, exit 0, no process left.
inside systemctl stop drcd
[ "$(property ActiveState)" = inactive ] && [ "$(property Result)" = success ] && [ "$(property ExecMainStatus)" = 0 ] ||
  private_fail "stop: $(property ActiveState) $(property Result) status $(property ExecMainStatus)"
grep -qF "drcd.service: Got notification message from PID $main (STOPPING=1, STATUS=SIGTERM: shutting down)" "$work/console.log" ||
  private_fail "systemd logged no STOPPING=1 from drcd"
tail -1 "$work/drcd.log" | grep -qx 'drcd: stopped' || private_fail "drcd did not stop cleanly"
left=$(inside pgrep -f 'self/ex[e] --worker' || true)
[ -z "$left" ] || private_fail "worker processes outlived the stop: $left"
note "private systemd: systemctl stop -> STOPPING=1, 'drcd: stopped', exit 0, no worker left"

# network.conf: tokens as a credential, another listen address.
printf 'drc-systemd-test-%s\n' "$RANDOM$RANDOM" >"$work/files/tokens"
token=$(cat "$work/files/tokens")
inside install -m 0600 /run/work/files/tokens /etc/drcd/tokens
inside install -m 0644 /run/work/files/network.conf /etc/systemd/system/drcd.service.d/network.conf
inside sh -c 'echo DRCD_LISTEN=0.0.0.0:8080 >>/etc/drcd/drcd.env'
inside systemctl daemon-reload
inside systemctl start --no-block drcd
wait_active
[ "$(property StatusText)" = "listening on 0.0.0.0:8080, 2 workers" ] || private_fail "STATUS with network.conf: $(property StatusText)"
call http://127.0.0.1:8080/v1/controllers
[ "$code" = 401 ] || private_fail "without a token: $code, not 401"
call -H "Authorization: Bearer $token" http://127.0.0.1:8080/v1/controllers
[ "$code" = 200 ] || private_fail "with the token: $code $(cat "$work/body")"
# An address outside localhost's 127.0.0.0/8 (TEST-NET-1, on the private
# network namespace's lo), to see the IP allow lists applied: open with
# network.conf, closed (drcd's answers dropped) with the unit's
# IPAddressDeny=any put back on top.
firewall="the IP allow lists not checked: no ip command (iproute2)"
if command -v ip >/dev/null; then
  inside ip address add 192.0.2.1/32 dev lo
  call -H "Authorization: Bearer $token" http://192.0.2.1:8080/healthz
  [ "$code" = 200 ] || private_fail "network.conf: 192.0.2.1 answered $code"
  inside sh -c 'printf "[Service]\nIPAddressDeny=any\n" >/etc/systemd/system/drcd.service.d/zz-deny.conf'
  inside systemctl daemon-reload
  inside systemctl restart --no-block drcd
  sleep 1
  wait_active
  call -H "Authorization: Bearer $token" http://127.0.0.1:8080/healthz
  [ "$code" = 200 ] || private_fail "IPAddressDeny=any: loopback answered $code"
  blocked=$(inside curl -sS -m 3 -o /dev/null -w '%{http_code}' -H "Authorization: Bearer $token" \
    http://192.0.2.1:8080/healthz 2>/dev/null || true)
  [ "$blocked" = 000 ] || private_fail "IPAddressAllow=localhost: 192.0.2.1 answered $blocked"
  firewall="reachable on 192.0.2.1; the unit's IP allow list (localhost) drops it"
fi
inside systemctl stop drcd
[ "$(property Result)" = success ] || private_fail "stop with network.conf: $(property Result)"
note "private systemd: network.conf -> tokens from the credential (401 without, 200 with), 0.0.0.0:8080; $firewall"

kill -s RTMIN+4 "$pid1"  # poweroff
for _ in $(seq 1 200); do kill -0 "$unshare_pid" 2>/dev/null || break; sleep 0.1; done
note "OK"
