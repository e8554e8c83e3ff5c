# PostgreSQL's own identity, apart from drcd's: it never calls the
# Kubernetes API, so no Role is bound and no token is mounted.
apiVersion: v1
kind: ServiceAccount
metadata:
  name: drc-postgres
  labels:
    app.kubernetes.io/name: postgresql
    app.kubernetes.io/part-of: drc
automountServiceAccountToken: false
