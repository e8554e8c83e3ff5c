# drcd on Kubernetes with several replicas: a Deployment of three drcds
# that share one PostgreSQL store (DRCD_STORE), so that any pod answers any
# request, behind the Service drcd of ../k8s (which selects them by the same
# labels). The store is a StatefulSet of one PostgreSQL 15 (the image of
# deploy/postgres/) on a PersistentVolumeClaim. This overlay takes ../k8s
# (settings, tokens, Service, ServiceAccount) and replaces its
# single-replica StatefulSet (and that one's headless Service) by them. It
# is beside ../k8s, not in it: kustomize refuses an overlay inside its base.
#
#   kubectl apply -k deploy/k8s-replicas -n NAMESPACE
#
# Before the first apply, beside what ../k8s/kustomization.yaml says:
#   - the image localhost/drc-postgres:15 (`podman build -t
#     localhost/drc-postgres:15 deploy/postgres`) on the nodes, as drcd's;
#   - postgres-secret.yaml holds a placeholder password that PostgreSQL
#     refuses when it makes its cluster: put the real one in an overlay of
#     this folder (see there);
#   - where ../k8s ran before, its StatefulSet is not removed by this apply
#     (kubectl apply prunes nothing): `kubectl delete statefulset drcd`
#     first, or the Service would also send requests to that drcd, with its
#     own SQLite store. Its PVC data-drcd-0 stays.
#
# tests/deploy/k8s_manifests_test.sh validates this folder with ../k8s
# offline (tests/deploy/validate_k8s_replicas.mjs).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../k8s
  - deployment.yaml
  - poddisruptionbudget.yaml
  - postgres-secret.yaml
  - postgres-serviceaccount.yaml
  - postgres-service.yaml
  - postgres-statefulset.yaml
patches:
  # The single drcd with its SQLite store, and its headless Service (which
  # gave that one pod its DNS name): the Deployment replaces both.
  - patch: |-
      $patch: delete
      apiVersion: apps/v1
      kind: StatefulSet
      metadata:
        name: drcd
  - patch: |-
      $patch: delete
      apiVersion: v1
      kind: Service
      metadata:
        name: drcd-pods
