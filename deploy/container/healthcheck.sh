#!/bin/sh
# The image's HEALTHCHECK: GET /healthz on the address drcd listens on
# (DRCD_LISTEN, HOST:PORT; a wildcard host is asked on loopback).
set -eu
listen=${DRCD_LISTEN:-127.0.0.1:8080}
port=${listen##*:}
host=${listen%:*}
case "$host" in
  0.0.0.0 | "" | "[::]" | "::") host=127.0.0.1 ;;
esac
exec curl --fail --silent --show-error --max-time 3 --output /dev/null "http://$host:$port/healthz"
