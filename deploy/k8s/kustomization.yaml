# drcd on Kubernetes: one drcd (a StatefulSet of exactly one pod) with its
# SQLite store on a PersistentVolumeClaim, HTTP/JSON on port 8080 behind a
# Service, bearer tokens from a Secret, DRCD_* settings and a DDS profile
# from ConfigMaps.
#
#   kubectl apply -k deploy/k8s -n NAMESPACE
#
# Before the first apply:
#   - the image localhost/drcd:0.1.0 (deploy/container/build.sh) must be on
#     the nodes (`podman save localhost/drcd:0.1.0 | ctr -n k8s.io images
#     import -` on each, `kind load image-archive`, ...), or pushed to a
#     registry and renamed with an overlay's `images:`;
#   - secret-tokens.yaml holds a placeholder that drcd refuses at start:
#     put the real tokens in an overlay, not in this folder (see there).
# The tokens and the settings are read when drcd starts: after changing
# them, `kubectl rollout restart statefulset/drcd`.
#
# tests/deploy/k8s_manifests_test.sh validates every file listed here
# offline, against the Kubernetes API schemas and drcd's own rules.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
# No `namespace:` here: the resources go where -n (or the context) says,
# and an overlay may pin one. The DDS peers of a plant name it
# (drcd-0.drcd-pods.NAMESPACE.svc.cluster.local).
resources:
  - serviceaccount.yaml
  - configmap.yaml
  - secret-tokens.yaml
  - service.yaml
  - statefulset.yaml
