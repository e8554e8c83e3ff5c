#!/bin/sh
# Starts PostgreSQL 15 for drcd's replicas, as the image's user postgres.
# On the first start (an empty volume) it makes the cluster in $PGDATA:
# UTF-8, the role DRC_POSTGRES_USER (default drcd, not a superuser) with the
# password of the file DRC_POSTGRES_PASSWORD_FILE and the database
# DRC_POSTGRES_DB (default drc) that it owns. drcd connects with
#   DRCD_STORE=postgresql://drcd:PASSWORD@HOST:5432/drc
# The password is read only then: to change it later, ALTER ROLE (as
# postgres, `psql -h /tmp`) and give drcd the new one.
set -eu
bin=/usr/lib/postgresql/15/bin
user=${DRC_POSTGRES_USER:-drcd}
database=${DRC_POSTGRES_DB:-drc}
fail() { echo "drc-postgres: $*" >&2; exit 1; }

if [ ! -s "$PGDATA/PG_VERSION" ]; then
  file=${DRC_POSTGRES_PASSWORD_FILE:?}
  [ -r "$file" ] || fail "no password file $file (a secret, readable by uid $(id -u))"
  password=$(head -n 1 "$file")
  # It goes into drcd's URL and into the SQL below unquoted by anything
  # else: letters, digits and - . _ ~ only, and long enough to be random.
  case $password in
    *[!A-Za-z0-9._~-]*) fail "$file: the password may only hold A-Z a-z 0-9 - . _ ~ (it is part of a URL)" ;;
  esac
  [ "${#password}" -ge 16 ] || fail "$file: the password must have at least 16 characters"
  case $user$database in
    *[!a-z0-9_]*) fail "DRC_POSTGRES_USER and DRC_POSTGRES_DB may only hold a-z 0-9 _" ;;
  esac
  echo "drc-postgres: a new cluster in $PGDATA: role $user, database $database" >&2
  # --no-locale: byte order, the same on every machine; drcd's text is ASCII ids.
  "$bin/initdb" --pgdata="$PGDATA" --username=postgres --encoding=UTF8 --no-locale \
    --auth-local=peer --auth-host=scram-sha-256 >/dev/null
  # Single-user mode: no server, no socket, nothing to connect to yet. One
  # statement per line. The password is stored as its SCRAM hash
  # (password_encryption's default).
  "$bin/postgres" --single -D "$PGDATA" -c log_min_messages=warning -c log_checkpoints=off postgres >/dev/null <<SQL
CREATE ROLE $user LOGIN PASSWORD '$password';
CREATE DATABASE $database OWNER $user;
SQL
fi

# Every interface of the container (its network is compose's or the pod's;
# pg_hba.conf decides who may log in), the Unix socket in /tmp (a tmpfs;
# /run/postgresql is not writable here) for the postgres user's psql.
exec "$bin/postgres" -D "$PGDATA" \
  -c hba_file=/etc/drc-postgres/pg_hba.conf \
  -c listen_addresses='*' \
  -c unix_socket_directories=/tmp \
  -c password_encryption=scram-sha-256
