# PostgreSQL 15, the store of every drcd replica: a StatefulSet of exactly
# one pod (one server writes the volume; an update stops the old pod before
# it starts the new one) with its cluster on a PersistentVolumeClaim. The
# image is deploy/postgres/'s: on an empty volume its entrypoint makes the
# cluster, the role drcd with the Secret's password and the database drc.
# One server is a single point of failure for the replicas: while it
# restarts, /readyz says 503 and the steps wait. For more, run PostgreSQL
# with replication (an operator), and point DRCD_STORE at its primary.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: drc-postgres
  labels:
    app.kubernetes.io/name: postgresql
    app.kubernetes.io/instance: drc-postgres
    app.kubernetes.io/part-of: drc
    app.kubernetes.io/version: "15"
spec:
  replicas: 1
  serviceName: drc-postgres
  selector:
    matchLabels:
      app.kubernetes.io/name: postgresql
      app.kubernetes.io/instance: drc-postgres
  podManagementPolicy: OrderedReady
  updateStrategy:
    type: RollingUpdate
  # Deleting the StatefulSet keeps the cluster's volume (every controller
  # and experiment): delete the PVC data-drc-postgres-0 yourself to drop it.
  persistentVolumeClaimRetentionPolicy:
    whenDeleted: Retain
    whenScaled: Retain
  template:
    metadata:
      labels:
        app.kubernetes.io/name: postgresql
        app.kubernetes.io/instance: drc-postgres
        app.kubernetes.io/part-of: drc
        app.kubernetes.io/version: "15"
    spec:
      serviceAccountName: drc-postgres
      automountServiceAccountToken: false
      enableServiceLinks: false
      # The preStop hook below stops PostgreSQL (a fast shutdown, a
      # checkpoint) well within this.
      terminationGracePeriodSeconds: 60
      securityContext:
        # The image's user postgres (999:999).
        runAsNonRoot: true
        runAsUser: 999
        runAsGroup: 999
        # The volume and the password file belong to the group 999.
        fsGroup: 999
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: postgres
          image: localhost/drc-postgres:15
          imagePullPolicy: IfNotPresent
          env:
            # The image's defaults, spelled out: the cluster in a
            # subdirectory of the volume (PostgreSQL wants it 0700, the
            # volume's root is not), the password file of the Secret below.
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
            - name: DRC_POSTGRES_PASSWORD_FILE
              value: /run/secrets/drc-postgres/password
            # The role and database of drcd's DRCD_STORE (deployment.yaml).
            - name: DRC_POSTGRES_USER
              value: drcd
            - name: DRC_POSTGRES_DB
              value: drc
          ports:
            - name: postgresql
              containerPort: 5432
              protocol: TCP
          # Ready when it accepts connections: only then does the Service
          # publish it. Alive while the port answers; a long recovery after a
          # crash is covered by the startup probe (up to 10 minutes).
          startupProbe:
            exec:
              command: ["/usr/lib/postgresql/15/bin/pg_isready", "--host=127.0.0.1", "--port=5432", "--quiet"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 120
          readinessProbe:
            exec:
              command: ["/usr/lib/postgresql/15/bin/pg_isready", "--host=127.0.0.1", "--port=5432", "--quiet"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:
            tcpSocket:
              port: postgresql
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 6
          # The kubelet stops a container with SIGTERM, PostgreSQL's smart
          # shutdown, which waits for every client to leave: drcd's
          # connections never do. A fast shutdown first closes them.
          lifecycle:
            preStop:
              exec:
                command: ["/usr/lib/postgresql/15/bin/pg_ctl", "stop", "--pgdata=/var/lib/postgresql/data/pgdata",
                          "--mode=fast", "--wait", "--timeout=50"]
          # Requests = limits (Guaranteed QoS): the store is the last pod to
          # be evicted. PostgreSQL's default shared_buffers (128 MB) and
          # drcd's connections (at most 8 per replica, 24 of the default
          # max_connections of 100) fit in 2 GiB.
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
            limits:
              cpu: "1"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            privileged: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
            runAsNonRoot: true
            runAsUser: 999
            runAsGroup: 999
            seccompProfile:
              type: RuntimeDefault
          volumeMounts:
            - name: data
              mountPath: /var/lib/postgresql/data
            - name: password
              mountPath: /run/secrets/drc-postgres
              readOnly: true
            # The Unix socket (psql -h /tmp) and temporary files, on the
            # read-only root.
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: password
          secret:
            secretName: drc-postgres
            defaultMode: 288  # 0440, group 999 by fsGroup
            items:
              - key: password
                path: password
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
  # ReadWriteOnce on a block-backed StorageClass: PostgreSQL's fsync needs a
  # real file system, not NFS. No storageClassName: the cluster's default.
  volumeClaimTemplates:
    - apiVersion: v1
      kind: PersistentVolumeClaim
      metadata:
        name: data
        labels:
          app.kubernetes.io/name: postgresql
          app.kubernetes.io/part-of: drc
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
