# drcd's address of its store: drc-postgres:5432 (DRCD_STORE in
# deployment.yaml). Headless: it is also the StatefulSet's governing
# Service, and its name resolves straight to the one PostgreSQL pod, once
# that is ready, with no virtual IP between drcd and its connections.
apiVersion: v1
kind: Service
metadata:
  name: drc-postgres
  labels:
    app.kubernetes.io/name: postgresql
    app.kubernetes.io/part-of: drc
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: postgresql
    app.kubernetes.io/instance: drc-postgres
  publishNotReadyAddresses: false
  ports:
    - name: postgresql
      port: 5432
      targetPort: postgresql
      protocol: TCP
