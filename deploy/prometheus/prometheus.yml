# Prometheus scraping drcd's /metrics (no token needed: /metrics, /healthz
# and /readyz are open, and hold no controller's data). In deploy/compose.yaml
# drcd is the host "drcd"; elsewhere, list its HOST:PORT.
global:
  scrape_interval: 15s
  evaluation_interval: 15s

scrape_configs:
  - job_name: drcd
    metrics_path: /metrics
    static_configs:
      - targets: ["drcd:8080"]
