# drcd's own identity, so that it shares no permissions with other workloads
# of the namespace. drcd never calls the Kubernetes API: no Role is bound,
# and no token is mounted (here and in the pod spec).
apiVersion: v1
kind: ServiceAccount
metadata:
  name: drcd
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
automountServiceAccountToken: false
