# drcd with its state on a volume and its bearer tokens as a secret, and
# Prometheus scraping its /metrics (deploy/prometheus/). For podman-compose
# or docker compose; no registry is needed:
#   deploy/container/build.sh        # localhost/drcd:latest (and the Debian base)
#   podman build --network host -t localhost/drc-prometheus:latest deploy/prometheus
#   head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > deploy/drcd-tokens; echo >> deploy/drcd-tokens
#   podman-compose -f deploy/compose.yaml up -d
# drcd answers on http://127.0.0.1:8080 (with a token), Prometheus on
# http://127.0.0.1:9090. DRCD_PORT, PROMETHEUS_PORT and DRCD_TOKENS_FILE
# (default deploy/drcd-tokens) change those.
name: drc

services:
  drcd:
    image: localhost/drcd:latest
    restart: on-failure
    # Every setting is a DRCD_* variable (drcd --help); the image listens on
    # 0.0.0.0:8080 with its state in /var/lib/drcd and its tokens from the
    # secret below.
    environment:
      DRCD_WORKERS: "2"
      DRCD_DURABILITY: power
      # The loopback DDS default reaches only this container; for a plant on
      # a network, use the network profile (deploy/dds/network-interface.xml)
      # with the host's network (network_mode: host).
      DRCD_DDS: "off"
      # podman-compose 1.0.3 ignores stop_grace_period: `down` sends
      # SIGKILL 10 s after SIGTERM, so drcd's own grace stays below that.
      DRCD_SHUTDOWN_GRACE_MS: "7000"
    secrets:
      - drcd-tokens
    volumes:
      - drcd-state:/var/lib/drcd
    # Published on loopback only; widen it when a firewall or proxy guards it.
    ports:
      - "127.0.0.1:${DRCD_PORT:-8080}:8080"
    read_only: true
    tmpfs:
      - /tmp
    security_opt:
      - no-new-privileges:true
    cap_drop:
      - ALL
    # The solver pool is sized for two cores.
    cpus: 2
    # drcd answers its in-flight steps within DRCD_SHUTDOWN_GRACE_MS (10 s)
    # of SIGTERM; compose's default of 10 s before SIGKILL is too short.
    stop_grace_period: 20s

  prometheus:
    image: localhost/drc-prometheus:latest
    build:
      context: prometheus
      dockerfile: Containerfile
    restart: on-failure
    depends_on:
      - drcd
    volumes:
      - ./prometheus/prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - prometheus-data:/var/lib/prometheus
    ports:
      - "127.0.0.1:${PROMETHEUS_PORT:-9090}:9090"
    read_only: true
    cap_drop:
      - ALL

secrets:
  drcd-tokens:
    file: ${DRCD_TOKENS_FILE:-./drcd-tokens}

volumes:
  drcd-state:
  prometheus-data:
