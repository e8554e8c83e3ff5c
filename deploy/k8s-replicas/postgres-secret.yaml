# The password of PostgreSQL's role drcd: read by PostgreSQL when it makes
# its cluster (the first start on an empty volume) and by every drcd
# replica, which puts it into DRCD_STORE (deployment.yaml).
#
# THIS IS A TEMPLATE. Its placeholder is deliberately not a valid password
# (it has spaces): PostgreSQL's first start refuses it ("the password may
# only hold A-Z a-z 0-9 - . _ ~"), rather than make a cluster whose
# password is in a public repository. The validator (tests/deploy/) fails
# if a usable password is ever committed here.
#
# Replace it outside git, e.g. with an overlay of this folder whose
# kustomization.yaml has
#   resources: [../k8s-replicas]   # or a path/URL to this folder
#   secretGenerator:
#     - name: drc-postgres
#       behavior: replace
#       files: [password]  # a local file, not committed
#       options: {disableNameSuffixHash: true}
# made with `head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > password`
# (letters and digits: it is part of a URL). The cluster keeps the password
# it was made with: to change it later, ALTER ROLE drcd PASSWORD '...' in
# the pod (`kubectl exec -it drc-postgres-0 -- psql -h /tmp`), then update
# this Secret and `kubectl rollout restart deployment/drcd`.
apiVersion: v1
kind: Secret
metadata:
  name: drc-postgres
  labels:
    app.kubernetes.io/name: postgresql
    app.kubernetes.io/part-of: drc
type: Opaque
stringData:
  password: REPLACE ME with a random password
