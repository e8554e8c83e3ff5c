# A PostgreSQL 15 server of a test's own, sourced after drcd_harness.sh
# (it uses $work, fail and note):
#
#   source "$(dirname "$0")/lib/postgres_harness.sh"
#   start_postgres            # initdb in $work/postgres, pg_ctl start
#   store_url=$(postgres_url drc)
#
# The server listens on 127.0.0.1 only, on a free port, with its socket in
# its own directory, trusts local logins (user drc) and is stopped with
# -m immediate by postgres_cleanup, which the test's on_cleanup must call.
# initdb and pg_ctl refuse to run as root: as root
# they run as the postgres user (Debian's postgresql-15 creates it).
#
# Functions:
#   start_postgres            initdb (first call) and start; sets pg_port.
#   stop_postgres [MODE]      pg_ctl stop -m MODE (default fast).
#   postgres_url DB           prints postgresql://drc@127.0.0.1:PORT/DB,
#                             creating DB on first use.
#   psql_drc DB SQL           runs SQL on DB and prints the rows.

pg_bin=${PG_BIN:-/usr/lib/postgresql/15/bin}
pg_data=$work/postgres
pg_port=""
pg_databases=" "

if [ ! -x "$pg_bin/initdb" ] || [ ! -x "$pg_bin/pg_ctl" ]; then
  # CI installs postgresql-15 (scripts/setup.sh): missing there is a failure.
  [ "${CI:-}" = true ] && fail "PostgreSQL 15 is not installed ($pg_bin)"
  echo "$test_name: skipped: PostgreSQL 15 is not installed ($pg_bin; scripts/setup.sh installs it)"
  exit 77
fi

as_postgres() {
  if [ "$(id -u)" = 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}

postgres_cleanup() {
  if [ -f "$pg_data/postmaster.pid" ]; then
    as_postgres "$pg_bin/pg_ctl" -D "$pg_data" -m immediate -t 10 stop >/dev/null 2>&1 || true
  fi
}

start_postgres() {
  if [ ! -f "$pg_data/PG_VERSION" ]; then
    # The postgres user must reach its directory through $work (mktemp's 0700).
    chmod 711 "$work"
    mkdir -p "$pg_data"
    chmod 700 "$pg_data"
    [ "$(id -u)" = 0 ] && chown postgres: "$pg_data"
    as_postgres "$pg_bin/initdb" -D "$pg_data" -A trust -U drc --no-sync >"$work/initdb.log" 2>&1 ||
      fail "initdb: $(tail -5 "$work/initdb.log")"
  fi
  local attempt candidate
  for attempt in 1 2 3 4 5; do
    # A port from a range of this test's own, moved on when it is taken.
    candidate=${pg_port:-$((20000 + ($$ * 7 + attempt * 131) % 20000))}
    if as_postgres "$pg_bin/pg_ctl" -D "$pg_data" -l "$pg_data/server.log" -w -t 30 \
      -o "-p $candidate -k $pg_data -c listen_addresses=127.0.0.1" start >/dev/null 2>&1; then
      pg_port=$candidate
      return 0
    fi
    [ -n "$pg_port" ] && fail "PostgreSQL did not start again on port $pg_port: $(tail -5 "$pg_data/server.log")"
  done
  fail "PostgreSQL did not start: $(tail -5 "$pg_data/server.log")"
}

stop_postgres() {
  as_postgres "$pg_bin/pg_ctl" -D "$pg_data" -m "${1:-fast}" -w -t 30 stop >/dev/null ||
    fail "pg_ctl stop: $(tail -5 "$pg_data/server.log")"
}

psql_drc() {
  "$pg_bin/psql" -X -q -t -A -h 127.0.0.1 -p "$pg_port" -U drc -d "$1" -c "$2"
}

postgres_url() {
  if [[ $pg_databases != *" $1 "* ]]; then
    "$pg_bin/createdb" -h 127.0.0.1 -p "$pg_port" -U drc "$1" || fail "createdb $1"
    pg_databases="$pg_databases$1 "
  fi
  echo "postgresql://drc@127.0.0.1:$pg_port/$1"
}
