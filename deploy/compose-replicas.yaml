# Two drcd replicas sharing one PostgreSQL store (DRCD_STORE), behind
# HAProxy (deploy/haproxy/haproxy.cfg): any replica answers any request,
# and one that stops is taken out within about 2 s. For podman-compose or
# docker compose; no registry is needed. As root, from the repository's root:
#   deploy/container/build.sh        # localhost/drcd:latest (and the Debian base)
#   podman build --network host -t localhost/drc-postgres:15 deploy/postgres
#   podman build --network host -t localhost/drc-haproxy:2.6 deploy/haproxy
#   (umask 077 && head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > deploy/drcd-tokens && echo >> deploy/drcd-tokens)
#   (umask 077 && head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > deploy/drc-postgres-password && echo >> deploy/drc-postgres-password)
#   chown 10001:10001 deploy/drcd-tokens               # drcd's user in its image
#   chown 999:10001 deploy/drc-postgres-password && chmod 0440 deploy/drc-postgres-password
#                                                      # postgres's user, drcd's group
#   podman-compose -f deploy/compose-replicas.yaml up -d
# drcd answers on http://127.0.0.1:8080 (with a token) through HAProxy, whose
# statistics are on http://127.0.0.1:8404/stats (Prometheus: /metrics);
# nothing else is published. DRCD_PORT, HAPROXY_STATS_PORT,
# DRCD_TOKENS_FILE and DRC_POSTGRES_PASSWORD_FILE change those. The password
# is read by PostgreSQL only when it makes its cluster, on the first start.
name: drc-replicas

# One definition for both replicas (YAML merge keys, which compose reads).
x-drcd: &drcd
  image: localhost/drcd:latest
  restart: on-failure
  depends_on:
    - postgres
  # drcd takes its store as a URL with the password in it; the password is
  # a secret file, so a shell puts it into DRCD_STORE and becomes drcd
  # ($$ is compose's escape for a literal $). The image has sh.
  entrypoint:
    - /bin/sh
    - -c
    - DRCD_STORE="postgresql://drcd:$$(cat /run/secrets/drc-postgres-password)@postgres:5432/drc" exec /usr/local/bin/drcd
  environment:
    DRCD_WORKERS: "2"
    DRCD_DURABILITY: power
    # The loopback DDS default reaches only the container itself.
    DRCD_DDS: "off"
    # podman-compose 1.0.3 ignores stop_grace_period: `down` sends SIGKILL
    # 10 s after SIGTERM, so drcd's own grace stays below that.
    DRCD_SHUTDOWN_GRACE_MS: "7000"
  secrets:
    - drcd-tokens
    - drc-postgres-password
  # The store is PostgreSQL: the image's data directory (DRCD_DATA_DIR)
  # keeps nothing that must outlive the container, so it is a tmpfs rather
  # than a volume. A new tmpfs is root's: mode 1777 lets drcd (uid 10001),
  # the container's only user, write in it.
  tmpfs:
    - /tmp
    - /var/lib/drcd:mode=1777
  read_only: true
  security_opt:
    - no-new-privileges:true
  cap_drop:
    - ALL
  cpus: 2
  stop_grace_period: 20s

services:
  postgres:
    image: localhost/drc-postgres:15
    build:
      context: postgres
      dockerfile: Containerfile
    restart: on-failure
    secrets:
      - drc-postgres-password
    volumes:
      - postgres-data:/var/lib/postgresql/data
    read_only: true
    # The Unix socket (psql as postgres: podman exec -it ... psql -h /tmp)
    # and PostgreSQL's own temporary files.
    tmpfs:
      - /tmp
    security_opt:
      - no-new-privileges:true
    cap_drop:
      - ALL
    # Its stop signal is SIGINT (the image's), a fast shutdown.
    stop_grace_period: 20s

  drcd-1:
    <<: *drcd
  drcd-2:
    <<: *drcd

  haproxy:
    image: localhost/drc-haproxy:2.6
    build:
      context: haproxy
      dockerfile: Containerfile
    restart: on-failure
    depends_on:
      - drcd-1
      - drcd-2
    environment:
      # Resolved through the compose network's DNS, again at run time: a
      # replica recreated with a new address is found.
      DRCD_REPLICA_1: drcd-1:8080
      DRCD_REPLICA_2: drcd-2:8080
      # Every interface of the container, so that the port below reaches
      # it; published on the host's loopback only.
      HAPROXY_STATS_ADDR: ":8404"
    volumes:
      - ./haproxy/haproxy.cfg:/etc/haproxy/haproxy.cfg:ro
    # Published on loopback only; widen it when a firewall guards it.
    ports:
      - "127.0.0.1:${DRCD_PORT:-8080}:8080"
      - "127.0.0.1:${HAPROXY_STATS_PORT:-8404}:8404"
    read_only: true
    security_opt:
      - no-new-privileges:true
    cap_drop:
      - ALL
    # Its stop signal is SIGUSR1 (the image's): the requests in flight end
    # first.
    stop_grace_period: 20s

secrets:
  drcd-tokens:
    file: ${DRCD_TOKENS_FILE:-./drcd-tokens}
  drc-postgres-password:
    file: ${DRC_POSTGRES_PASSWORD_FILE:-./drc-postgres-password}

volumes:
  postgres-data:
