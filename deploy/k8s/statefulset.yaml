# drcd itself.
#
# A StatefulSet of exactly ONE replica, never more: drcd keeps controllers
# and experiments in SQLite in its data directory, and SQLite has one
# writer. Two pods cannot share that store (ReadWriteOnce, and drcd locks
# it), and two stores would be two daemons that do not know each other's
# controllers. A StatefulSet rather than a Deployment because it never runs
# two pods of the same identity at once: an update or a node failure
# replaces the pod only after the old one has stopped, so the volume never
# has two drcds on it. (To serve more load, run further drcd StatefulSets
# of their own, each with its own store, tokens and DDS domain.)
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: drcd
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/instance: drcd
    app.kubernetes.io/part-of: drc
    app.kubernetes.io/version: "0.1.0"
spec:
  replicas: 1  # the SQLite store has one writer: see above
  serviceName: drcd-pods  # headless: the pod's DNS name (service.yaml)
  selector:
    matchLabels:
      app.kubernetes.io/name: drcd
      app.kubernetes.io/instance: drcd
  # An update stops the old pod before it starts the new one.
  podManagementPolicy: OrderedReady
  updateStrategy:
    type: RollingUpdate
  # Deleting or scaling the StatefulSet keeps the store's volume: it holds
  # every controller and experiment. Delete the PVC data-drcd-0 yourself to
  # drop them.
  persistentVolumeClaimRetentionPolicy:
    whenDeleted: Retain
    whenScaled: Retain
  template:
    metadata:
      labels:
        app.kubernetes.io/name: drcd
        app.kubernetes.io/instance: drcd
        app.kubernetes.io/part-of: drc
        app.kubernetes.io/version: "0.1.0"
      annotations:
        # For a Prometheus that discovers pods by these annotations: /metrics
        # needs no token.
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      serviceAccountName: drcd
      # drcd never calls the Kubernetes API: no token in the pod.
      automountServiceAccountToken: false
      # Without this, the kubelet puts DRCD_SERVICE_HOST, DRCD_PORT, ... for
      # the Service "drcd" into the environment: variables in drcd's own
      # DRCD_* namespace that no setting should ever meet.
      enableServiceLinks: false
      # drcd, on SIGTERM, stops taking requests, waits up to
      # DRCD_SHUTDOWN_GRACE_MS (10 s) for running work, closes the store and
      # exits 0. 30 s leaves that wait and the store's close their time
      # before the kubelet's SIGKILL (which the store survives too, but the
      # requests in flight then get no answer).
      terminationGracePeriodSeconds: 30
      securityContext:
        # The image's user drcd (10001:10001); runAsNonRoot lets the kubelet
        # refuse an image that would run as root.
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The volume and the secret's file are group 10001, so drcd may read
        # and write them whatever the storage's own ownership.
        fsGroup: 10001
        # Re-own the volume only when its root is not already 10001: a large
        # store is not walked at every start.
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: drcd
          # deploy/container/build.sh; an overlay's `images:` renames it for
          # a registry.
          image: localhost/drcd:0.1.0
          # A localhost/ image is on a node only if it was loaded there, and
          # no registry has it: use the node's copy (where it is missing the
          # pod says ErrImagePull).
          imagePullPolicy: IfNotPresent
          # No command or args: the image's entrypoint is drcd, and every
          # setting comes from the environment.
          envFrom:
            - configMapRef:
                name: drcd-env
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          # HTTP threads answer the probes and never solve, and /healthz,
          # /readyz and /metrics are answered even when every connection slot
          # is taken: a busy drcd still looks alive.
          #
          # Startup: drcd listens only once it has opened the store, loaded
          # every controller, resumed the experiments (and started DDS),
          # which a large store makes take a while: up to 2 minutes before
          # the liveness probe takes over.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 60
          # Liveness: the process answers HTTP. Failing it restarts drcd.
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # Readiness: a solver worker is alive (and, with DDS on, the DDS
          # participant is): only then does the Service send requests. A
          # worker that crashed is restarted by drcd; meanwhile /readyz is 503.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          # Requests = limits, so the pod is in the Guaranteed QoS class: the
          # last to be evicted, and with the kubelet's static CPU manager its
          # two CPUs are its own (the two solver workers, DRCD_WORKERS=2,
          # each use one; a control step's latency is the product).
          #
          # Memory: each worker may grow to its RLIMIT_AS,
          # DRCD_WORKER_MEMORY_MB = 4096 MiB (a request's estimated working
          # set is capped at 1 GiB, but a solver's address space is larger),
          # and drcd's main process needs up to about 1 GiB (an 8 MiB body on
          # each HTTP thread, SQLite's cache, DDS). 2 x 4096 MiB + 1 GiB =
          # 9 GiB, so a runaway solve hits its worker's own limit first: drcd
          # answers that job 503 and restarts the worker. Below that figure
          # the cgroup's OOM killer would act first, and on cgroup v2
          # (Kubernetes 1.28 and later) it kills the whole container, every
          # request and the DDS endpoint with it. To give drcd less, lower
          # DRCD_WORKER_MEMORY_MB with it (limit >= 2 x that + 1 GiB; the
          # validator checks the rule). Typical use is far below the limit.
          resources:
            requests:
              cpu: "2"
              memory: 9Gi
            limits:
              cpu: "2"
              memory: 9Gi
          securityContext:
            allowPrivilegeEscalation: false
            privileged: false
            # drcd writes only to /var/lib/drcd (and /tmp, below).
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
            runAsNonRoot: true
            runAsUser: 10001
            runAsGroup: 10001
            seccompProfile:
              type: RuntimeDefault
          volumeMounts:
            - name: data
              mountPath: /var/lib/drcd
            - name: tokens
              mountPath: /run/secrets/drcd
              readOnly: true
            - name: dds-config
              mountPath: /etc/drcd/dds-config
              readOnly: true
            # A writable /tmp on the read-only root, for what a library may
            # put there (SQLite's temporary files of a large sort, say).
            - name: tmp
              mountPath: /tmp
      volumes:
        # The file "tokens", mode 0440 (288), group 10001 by fsGroup.
        - name: tokens
          secret:
            secretName: drcd-tokens
            defaultMode: 288
            items:
              - key: tokens
                path: tokens
        - name: dds-config
          configMap:
            name: drcd-dds
            defaultMode: 292  # 0444
            items:
              - key: profile.xml
                path: profile.xml
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
  # The SQLite store: one volume per pod identity, kept across restarts,
  # rescheduling and updates (data-drcd-0). ReadWriteOnce: one node mounts
  # it (a CSI driver that has ReadWriteOncePod may use that: one pod).
  # Put it on a local or block-backed StorageClass: SQLite's locking and
  # fsync need a real filesystem, not NFS. No storageClassName: the
  # cluster's default class.
  volumeClaimTemplates:
    - apiVersion: v1
      kind: PersistentVolumeClaim
      metadata:
        name: data
        labels:
          app.kubernetes.io/name: drcd
          app.kubernetes.io/part-of: drc
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
