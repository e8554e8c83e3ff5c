# A voluntary disruption (a node drained for maintenance, a cluster
# upgrade) evicts at most one drcd replica at a time: two of the three keep
# answering. Failures (a node lost) are not bound by it.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: drcd
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: drcd
      app.kubernetes.io/instance: drcd
